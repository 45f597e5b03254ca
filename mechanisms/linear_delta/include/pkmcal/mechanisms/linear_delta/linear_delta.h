#pragma once
// The linear delta (Kossel/Rostock): three vertical rails, parallelogram arms, a platform
// that translates (contract section 2), declared by its limbs (limbs/sphere_limbs.h): limb i's
// carriage joint moves on the line C_i + q_i a_i, its arms keep the platform joint e_i at
// arm_length from it, the platform hangs below the carriages.
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/mechanisms/limbs/sphere_limbs.h"

namespace pkmcal::linear_delta {

inline constexpr const char* kMechanismName = "linear-delta";
/// Default half-range of the carriages' travel for simulation grids (m).
inline constexpr double kDefaultInputRange = 0.05;

struct LinearDeltaDesign {
  double rail_radius = 0.20;
  double platform_radius = 0.05;
  double arm_length = 0.30;
  double home_height = 0.60;
};

/// The identified form of the design: towers at 210, 330, 90 degrees, C_i = rail_radius u_i +
/// home_height z, a_i = z, e_i = platform_radius u_i, L_i = arm_length, R0 = I.
limbs::SphereLimbGeometry NominalGeometry(const LinearDeltaDesign& design);
limbs::SphereLimbDeclaration Declaration();
MechanismType LinearDeltaMechanismType();

}  // namespace pkmcal::linear_delta
