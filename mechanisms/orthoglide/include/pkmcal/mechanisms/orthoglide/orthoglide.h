#pragma once
// The Orthoglide: a translational 3-PUU (parallelogram) machine with three orthogonal linear
// actuators, declared from its limbs alone (limbs/sphere_limbs.h); no kinematics of its own.
// Limb i = 1, 2, 3 moves its carriage joint along the axis x_i of {S} (x, y, z):
//   C_i = -(platform_offset + arm_length) x_i,  a_i = x_i,  e_i = -platform_offset x_i in {T},
//   L_i = arm_length, R0 = I.
// At input 0 the platform is at the origin of {S} with every arm along its actuator's axis
// (the isotropic configuration); the platform is on the side of the carriages' triangle that
// its normal (1, 1, 1)/sqrt 3 points to.
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/mechanisms/limbs/sphere_limbs.h"

namespace pkmcal::orthoglide {

inline constexpr const char* kMechanismName = "orthoglide";
/// Default half-range of the carriages' travel for simulation grids (m).
inline constexpr double kDefaultInputRange = 0.05;

struct OrthoglideDesign {
  double platform_offset = 0.05;
  double arm_length = 0.30;
};

limbs::SphereLimbGeometry NominalGeometry(const OrthoglideDesign& design);
limbs::SphereLimbDeclaration Declaration();
MechanismType OrthoglideMechanismType();

}  // namespace pkmcal::orthoglide
