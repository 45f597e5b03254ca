// A pkmcal mechanism plugin, built against the installed package: the 6-PUS ("hexaslide"), a
// 6-DOF platform on six links of constant length whose lower ends slide on six rails,
// declared by its limbs (pkmcal/mechanisms/limbs/sphere_limbs.h). Leg k: an actuated slider
// on the rail C_k + q_k a_k (P), a universal joint (U), the link of length L_k, a spherical
// joint at e_k in {T} (S): the platform joint keeps on a sphere whose centre slides along a
// line. From that declaration the framework derives the closure |R e_k + p - C_k - q_k a_k|
// = L_k and its Jacobians, the FK start, the closed-form IK, the identified schema
// {"legs": [{"C", "a", "e", "L"}, x6]}, re-expression, perturbation and the staged plan (one
// PointOnSlidingSphere sub-problem per leg).
//
// Nominal: vertical rails through C_k = base_radius [cos b_k, sin b_k, 0] (input 0 puts the U
// joint there), platform joints platform_radius [cos t_k, sin t_k, 0] in {T}, zig-zag as in the
// 6-UPS: with m = 120deg floor((k-1)/2), b_k = m -+ base_half_angle and
// t_k = m -+ (60deg - platform_half_angle), minus for odd k, plus for even k.
#include <cmath>

#include "pkmcal/framework/plugin_api.h"
#include "pkmcal/mechanisms/limbs/sphere_limbs.h"

namespace pus6 {
using namespace pkmcal;
using Eigen::Vector3d;

limbs::SphereLimbGeometry NominalGeometry(const ModelNode& nominal) {
  const double rb = nominal.PositiveNumber("base_radius");
  const double rp = nominal.PositiveNumber("platform_radius");
  const double hb = nominal.Number("base_half_angle"), hp = nominal.Number("platform_half_angle");
  const double l = nominal.PositiveNumber("leg_length");
  limbs::SphereLimbGeometry geometry;
  for (int k = 0; k < 6; ++k) {
    const double sign = k % 2 == 0 ? -1.0 : 1.0, m = (k / 2) * 2.0 * M_PI / 3.0;
    const double beta = m + sign * hb, tau = m + sign * (M_PI / 3.0 - hp);
    limbs::SphereLimb leg;
    leg.point = rb * Vector3d(std::cos(beta), std::sin(beta), 0.0);  // the rail's C
    leg.direction = Vector3d::UnitZ();                               // and its direction a
    leg.e = rp * Vector3d(std::cos(tau), std::sin(tau), 0.0);
    leg.L = l;
    if (!(l > (leg.point - leg.e).norm())) {
      nominal.Child("leg_length").Fail("too short to reach from the rails to the platform");
    }
    geometry.limbs.push_back(leg);
  }
  return geometry;
}

MechanismType Pus6Type() {
  limbs::SphereLimbDeclaration declaration;
  declaration.name = "6-PUS";
  declaration.path = limbs::CentrePath::kLine;        // P-U-S: the centre slides on a line
  declaration.motion = limbs::PlatformMotion::kFull;  // six limbs, the platform turns
  declaration.platform_side = 1.0;                    // the links reach up from the sliders
  declaration.chain = "leg";                          // files' "legs", blocks "leg1.L"
  return limbs::SphereLimbMechanismType(
      declaration,
      {"base_radius", "base_half_angle", "platform_radius", "platform_half_angle", "leg_length"},
      NominalGeometry,
      [](ModelWriter& nominal) {
        nominal.Set("base_radius", 0.5);
        nominal.Set("base_half_angle", 0.2618);
        nominal.Set("platform_radius", 0.3);
        nominal.Set("platform_half_angle", 0.2618);
        nominal.Set("leg_length", 0.5);
      },
      0.05);  // the default half-range of the inputs for simulation grids (m)
}

}  // namespace pus6

PKMCAL_REGISTER_MECHANISM_PLUGIN(pus6::Pus6Type);
