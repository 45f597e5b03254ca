#include "pkmcal/mechanisms/rps3/rps3_inverse_kinematics.h"

#include <fmt/format.h>

#include <array>
#include <cmath>

#include "pkmcal/constraints/points_on_three_planes.h"

namespace pkmcal::rps3 {

double NominalGamma(double alpha, double beta) {
  return std::atan2(-std::sin(alpha) * std::sin(beta), std::cos(alpha) + std::cos(beta));
}

std::optional<Pose> ParasiticMotion(const Rps3Geometry& geometry, double alpha, double beta,
                                    double z, std::string* why) {
  std::array<PlaneAndPoint, 3> planes;
  for (int i = 0; i < 3; ++i) {
    const Rps3Limb& limb = geometry.limbs[i];
    planes[i] = {limb.n, limb.d(), limb.s};
  }
  return PoseOnThreePlanes(planes, alpha, beta, z, NominalGamma(alpha, beta), why);
}

InverseKinematicsResult LegInputs(const Rps3Geometry& geometry, const Pose& pose) {
  InverseKinematicsResult result;
  result.inputs.resize(3);
  const Eigen::Vector3d up = BaseNormal(geometry);
  for (int i = 0; i < 3; ++i) {
    const Rps3Limb& limb = geometry.limbs[i];
    const Eigen::Vector3d leg = pose.Apply(limb.s) - limb.A;  // S_i - A_i
    if (!(leg.dot(up) > 0.0)) {
      result.failure = fmt::format(
          "limb {}: the spherical joint is {:.3g} m below its base joint: the legs reach upward",
          i + 1, -leg.dot(up));
      return result;
    }
    result.inputs[i] = leg.norm() - limb.L;
  }
  result.ok = true;
  return result;
}

}  // namespace pkmcal::rps3
