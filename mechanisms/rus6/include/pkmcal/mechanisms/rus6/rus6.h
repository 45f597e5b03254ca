#pragma once
// The 6-RUS rotary hexapod, declared by its limbs only (limbs/sphere_limbs.h): six motors on
// the base turn cranks about horizontal axes; a rod of constant length joins each crank's tip
// (universal joint) to the platform (spherical joint). Limb k's rod keeps the platform joint
// e_k at rod_length from the tip A_k + Rot(axis_k, q_k) c_k: a sphere whose centre rides a
// circle, with a platform free in all six degrees of freedom.
//
// Nominal: the motor pivots A_k = base_radius [cos b_k, sin b_k, 0] with the axis tangential,
// axis_k = [-sin b_k, cos b_k, 0], and the crank radial outwards, c_k = crank_length
// [cos b_k, sin b_k, 0] (input 0: the cranks horizontal, their tips moving vertically); the
// platform joints e_k = platform_radius [cos t_k, sin t_k, 0]; rods of rod_length. The angles
// zig-zag as the 6-UPS's: with m = 120deg floor((k-1)/2), b_k = m -+ base_half_angle and
// t_k = m -+ (60deg - platform_half_angle), minus for odd k, plus for even k. The platform
// is above the base, the rods reaching up from the crank tips.
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/mechanisms/limbs/sphere_limbs.h"

namespace pkmcal::rus6 {

inline constexpr const char* kMechanismName = "6-RUS";
/// Default half-range of the crank angles for simulation grids (rad): the tips move by up to
/// +-0.15 sin(0.3) = +-44 mm.
inline constexpr double kDefaultInputRange = 0.3;

struct Rus6Design {
  double base_radius = 0.35;            ///< |O A_k|, the motor pivots
  double base_half_angle = 0.2618;      ///< half the angle between a base pair's pivots
  double crank_length = 0.15;           ///< |c_k|
  double platform_radius = 0.30;        ///< |e_k|
  double platform_half_angle = 0.2618;  ///< half the angle between a platform pair's joints
  double rod_length = 0.50;             ///< L_k
};

/// The identified form of the design (above).
limbs::SphereLimbGeometry NominalGeometry(const Rus6Design& design);
limbs::SphereLimbDeclaration Declaration();
MechanismType Rus6MechanismType();

}  // namespace pkmcal::rus6
