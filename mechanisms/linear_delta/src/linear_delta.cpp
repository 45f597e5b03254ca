#include "pkmcal/mechanisms/linear_delta/linear_delta.h"

#include <cmath>

namespace pkmcal::linear_delta {

limbs::SphereLimbGeometry NominalGeometry(const LinearDeltaDesign& design) {
  limbs::SphereLimbGeometry geometry;
  for (const double degrees : {210.0, 330.0, 90.0}) {
    const double theta = degrees * M_PI / 180.0;
    const Eigen::Vector3d u(std::cos(theta), std::sin(theta), 0.0);
    limbs::SphereLimb limb;
    limb.point = design.rail_radius * u + design.home_height * Eigen::Vector3d::UnitZ();
    limb.direction = Eigen::Vector3d::UnitZ();
    limb.e = design.platform_radius * u;
    limb.L = design.arm_length;
    geometry.limbs.push_back(limb);
  }
  return geometry;
}

limbs::SphereLimbDeclaration Declaration() {
  limbs::SphereLimbDeclaration declaration;
  declaration.name = kMechanismName;
  declaration.path = limbs::CentrePath::kLine;
  declaration.platform_side = -1.0;  // the arms reach down from the carriages
  return declaration;
}

MechanismType LinearDeltaMechanismType() {
  const LinearDeltaDesign defaults;
  return limbs::SphereLimbMechanismType(
      Declaration(), {"rail_radius", "platform_radius", "arm_length", "home_height"},
      {defaults.rail_radius, defaults.platform_radius, defaults.arm_length, defaults.home_height},
      [](const std::vector<double>& d) {
        return NominalGeometry(LinearDeltaDesign{d[0], d[1], d[2], d[3]});
      },
      kDefaultInputRange);
}

}  // namespace pkmcal::linear_delta
