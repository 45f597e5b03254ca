#pragma once
// The local frame of a plane, in which a limb that moves in the plane becomes a planar
// linkage (the seed's Eq. 12).

#include <Eigen/Core>

#include "pkmcal/framework/pose.h"

namespace pkmcal {

/// The frame {O} of the plane n.x = d (n a unit vector): origin d n, z axis n, x axis towards
/// the projection of `toward` onto the plane, y = z x x. When `toward` projects onto the
/// origin (it lies on the normal through it), x is any unit vector in the plane.
/// Points in the plane have z = 0 in {O}: frame.Inverse().Apply(p).head<2>() are their planar
/// coordinates, and frame.Apply({x, y, 0}) maps planar coordinates back.
Pose PlaneFrame(const Eigen::Vector3d& n, double d, const Eigen::Vector3d& toward);

}  // namespace pkmcal
