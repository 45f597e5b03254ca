#include "pkmcal/mechanisms/rotary_delta/rotary_delta.h"

#include <cmath>

namespace pkmcal::rotary_delta {

limbs::SphereLimbGeometry NominalGeometry(const RotaryDeltaDesign& design) {
  limbs::SphereLimbGeometry geometry;
  for (const double degrees : {210.0, 330.0, 90.0}) {
    const double theta = degrees * M_PI / 180.0;
    const Eigen::Vector3d u(std::cos(theta), std::sin(theta), 0.0);
    const Eigen::Vector3d v(-std::sin(theta), std::cos(theta), 0.0);
    limbs::SphereLimb limb;
    limb.point = design.base_radius * u;
    limb.direction = v;
    limb.crank = design.crank_length * u;
    limb.e = design.platform_radius * u;
    limb.L = design.arm_length;
    geometry.limbs.push_back(limb);
  }
  return geometry;
}

limbs::SphereLimbDeclaration Declaration() {
  limbs::SphereLimbDeclaration declaration;
  declaration.name = kMechanismName;
  declaration.path = limbs::CentrePath::kCircle;
  declaration.platform_side = -1.0;  // the platform hangs below the base
  declaration.elbow_sign = 1.0;      // the cranks' elbows outwards
  return declaration;
}

MechanismType RotaryDeltaMechanismType() {
  const RotaryDeltaDesign defaults;
  return limbs::SphereLimbMechanismType(
      Declaration(), {"base_radius", "platform_radius", "crank_length", "arm_length"},
      {defaults.base_radius, defaults.platform_radius, defaults.crank_length, defaults.arm_length},
      [](const std::vector<double>& d) {
        return NominalGeometry(RotaryDeltaDesign{d[0], d[1], d[2], d[3]});
      },
      kDefaultInputRange);
}

}  // namespace pkmcal::rotary_delta
