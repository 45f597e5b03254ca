#pragma once
// Frames built from three measured reflector points: the seed's Eqs. (22) and (23).

#include <Eigen/Core>
#include <optional>
#include <string>

#include "pkmcal/framework/pose.h"

namespace pkmcal {

/// Three reflector centres measured by the tracker, in the tracker's frame (metres).
struct ReflectorTriangle {
  Eigen::Vector3d first, second, third;
};

/// Eq. (23): origin at the centroid, first axis from the centroid through the first point,
/// third axis along (second - first) x (third - second), second axis = third x first.
/// Returns the frame's pose in the tracker frame, or nothing when the triangle is degenerate
/// (coincident or collinear points: the sine of its smallest angle below 1e-6, or an edge
/// below 1e-9 m); `why` then says which.
std::optional<Pose> FrameFromReflectors(const ReflectorTriangle& triangle, std::string* why);

/// Eq. (22): the pose of {T} (from the platform reflectors) in {S} (from the base ones).
Pose RelativePose(const Pose& base_in_tracker, const Pose& tool_in_tracker);

}  // namespace pkmcal
