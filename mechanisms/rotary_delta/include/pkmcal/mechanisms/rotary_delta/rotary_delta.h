#pragma once
// The rotary (Clavel) delta (contract section 2), declared by its limbs
// (limbs/sphere_limbs.h): limb i's crank tip moves on the circle A_i + Rot(axis_i, q_i) c_i,
// its parallelogram forearms keep the platform joint e_i at arm_length from it, the platform
// hangs below the base with the cranks' elbows outwards.
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/mechanisms/limbs/sphere_limbs.h"

namespace pkmcal::rotary_delta {

inline constexpr const char* kMechanismName = "rotary-delta";
/// Default half-range of the crank angles for simulation grids (rad).
inline constexpr double kDefaultInputRange = 0.3;

struct RotaryDeltaDesign {
  double base_radius = 0.20;
  double platform_radius = 0.05;
  double crank_length = 0.20;
  double arm_length = 0.50;
};

/// The identified form of the design: limbs at 210, 330, 90 degrees, A_i = base_radius u_i,
/// axis_i = v_i, c_i = crank_length u_i, e_i = platform_radius u_i, L_i = arm_length, R0 = I.
limbs::SphereLimbGeometry NominalGeometry(const RotaryDeltaDesign& design);
limbs::SphereLimbDeclaration Declaration();
MechanismType RotaryDeltaMechanismType();

}  // namespace pkmcal::rotary_delta
