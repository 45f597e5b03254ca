#include "pkmcal/framework/reflector_frame.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace pkmcal {

std::optional<Pose> FrameFromReflectors(const ReflectorTriangle& t, std::string* why) {
  const Eigen::Vector3d e1 = t.second - t.first, e2 = t.third - t.second, e3 = t.first - t.third;
  const double shortest = std::min({e1.norm(), e2.norm(), e3.norm()});
  if (shortest < 1e-9) {
    if (why) *why = fmt::format("coincident reflector points (an edge of {:.3g} m)", shortest);
    return std::nullopt;
  }
  const Eigen::Vector3d normal = e1.cross(e2);
  // |e1 x e2| = |e1||e2| sin(angle); the smallest angle's sine bounds how well w is defined.
  const double longest = std::max({e1.norm(), e2.norm(), e3.norm()});
  const double sine = normal.norm() / (longest * longest);
  if (!(sine >= 1e-6)) {
    if (why) *why = fmt::format("collinear reflector points (sine of angle {:.3g})", sine);
    return std::nullopt;
  }
  Pose frame;
  frame.position = (t.first + t.second + t.third) / 3.0;  // Eq. (23)
  const Eigen::Vector3d u = (t.first - frame.position).normalized();
  const Eigen::Vector3d w = normal.normalized();
  const Eigen::Vector3d v = w.cross(u);
  frame.rotation.col(0) = u;
  frame.rotation.col(1) = v;
  frame.rotation.col(2) = w;
  return frame;
}

Pose RelativePose(const Pose& base_in_tracker, const Pose& tool_in_tracker) {
  return base_in_tracker.Inverse() * tool_in_tracker;  // Eq. (22)
}

}  // namespace pkmcal
