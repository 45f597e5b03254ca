#include "pkmcal/mechanisms/rus6/rus6.h"

#include <cmath>

namespace pkmcal::rus6 {

limbs::SphereLimbGeometry NominalGeometry(const Rus6Design& design) {
  limbs::SphereLimbGeometry geometry;
  for (int k = 0; k < 6; ++k) {
    const double sign = k % 2 == 0 ? -1.0 : 1.0, m = (k / 2) * 2.0 * M_PI / 3.0;
    const double beta = m + sign * design.base_half_angle;
    const double tau = m + sign * (M_PI / 3.0 - design.platform_half_angle);
    const Eigen::Vector3d radial(std::cos(beta), std::sin(beta), 0.0);
    limbs::SphereLimb limb;
    limb.point = design.base_radius * radial;
    limb.direction = Eigen::Vector3d(-std::sin(beta), std::cos(beta), 0.0);
    limb.crank = design.crank_length * radial;
    limb.e = design.platform_radius * Eigen::Vector3d(std::cos(tau), std::sin(tau), 0.0);
    limb.L = design.rod_length;
    geometry.limbs.push_back(limb);
  }
  return geometry;
}

limbs::SphereLimbDeclaration Declaration() {
  limbs::SphereLimbDeclaration declaration;
  declaration.name = kMechanismName;
  declaration.path = limbs::CentrePath::kCircle;
  declaration.motion = limbs::PlatformMotion::kFull;
  declaration.platform_side = 1.0;  // the platform above the base
  // axis . (crank x rod) with the crank radial, the axis tangential and the rod reaching up:
  // (u x z) . v = -1.
  declaration.elbow_sign = -1.0;
  return declaration;
}

MechanismType Rus6MechanismType() {
  const std::vector<std::string> keys = {"base_radius",     "base_half_angle",     "crank_length",
                                         "platform_radius", "platform_half_angle", "rod_length"};
  const Rus6Design d;
  const std::vector<double> defaults = {d.base_radius,     d.base_half_angle,     d.crank_length,
                                        d.platform_radius, d.platform_half_angle, d.rod_length};
  return limbs::SphereLimbMechanismType(
      Declaration(), keys,
      [keys](const ModelNode& nominal) {
        std::vector<double> v;
        for (const std::string& key : keys) v.push_back(nominal.PositiveNumber(key));
        for (const char* key : {"base_half_angle", "platform_half_angle"}) {
          if (!(nominal.Number(key) < M_PI / 3.0)) {
            nominal.Child(key).Fail("must be below pi/3 rad (a pair may not reach the next pair)");
          }
        }
        const limbs::SphereLimbGeometry geometry =
            NominalGeometry(Rus6Design{v[0], v[1], v[2], v[3], v[4], v[5]});
        for (const limbs::SphereLimb& limb : geometry.limbs) {
          // At input 0 the crank tip and the platform joint lie in the base plane's parallel
          // planes: the rod must span their horizontal distance.
          const Eigen::Vector3d tip = limb.point + limb.crank;
          if (!(limb.L > (tip - limb.e).norm())) {
            nominal.Child("rod_length")
                .Fail("too short to reach from the crank tips to the platform");
          }
        }
        return geometry;
      },
      [keys, defaults](ModelWriter& nominal) {
        for (size_t k = 0; k < keys.size(); ++k) nominal.Set(keys[k], defaults[k]);
      },
      kDefaultInputRange);
}

}  // namespace pkmcal::rus6
