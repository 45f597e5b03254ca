#include "pkmcal/mechanisms/orthoglide/orthoglide.h"

namespace pkmcal::orthoglide {

limbs::SphereLimbGeometry NominalGeometry(const OrthoglideDesign& design) {
  limbs::SphereLimbGeometry geometry;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d::Unit(i);
    limbs::SphereLimb limb;
    limb.point = -(design.platform_offset + design.arm_length) * axis;
    limb.direction = axis;
    limb.e = -design.platform_offset * axis;
    limb.L = design.arm_length;
    geometry.limbs.push_back(limb);
  }
  return geometry;
}

limbs::SphereLimbDeclaration Declaration() {
  limbs::SphereLimbDeclaration declaration;
  declaration.name = kMechanismName;
  declaration.path = limbs::CentrePath::kLine;
  declaration.platform_side = 1.0;
  return declaration;
}

MechanismType OrthoglideMechanismType() {
  const OrthoglideDesign defaults;
  return limbs::SphereLimbMechanismType(
      Declaration(), {"platform_offset", "arm_length"},
      {defaults.platform_offset, defaults.arm_length},
      [](const std::vector<double>& d) {
        return NominalGeometry(OrthoglideDesign{d[0], d[1]});
      },
      kDefaultInputRange);
}

}  // namespace pkmcal::orthoglide
