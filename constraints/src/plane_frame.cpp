#include "pkmcal/constraints/plane_frame.h"

namespace pkmcal {

Pose PlaneFrame(const Eigen::Vector3d& n, double d, const Eigen::Vector3d& toward) {
  Pose frame;
  frame.position = d * n;
  Eigen::Vector3d x = toward - n.dot(toward) * n;
  if (x.norm() < 1e-9) x = n.unitOrthogonal();
  x.normalize();
  frame.rotation.col(0) = x;
  frame.rotation.col(1) = n.cross(x);
  frame.rotation.col(2) = n;
  return frame;
}

}  // namespace pkmcal
