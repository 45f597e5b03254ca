#pragma once
// The staged calibration of the 3-RPS, in the spirit of the seed's two steps
// (framework/calibration_plan.h).
//
// Blocks, per limb i = 1..3: "limb<i>.n" (S2), ".d" (the leg plane's offset), ".s", ".A", ".L".
// Stage "leg-planes" (the seed's step 1, Eqs. 8-11, exactly as for the 3-PRS), one sub-problem
//   per limb: n, d, s from n.(R_j s + p_j) = d over the rows j (PointOnPlane); 6 free
//   parameters (n on S2).
// Stage "planar-legs" (step 2), after leg-planes: in the leg plane's frame {O_i} (Eq. 12), the
//   planar R-P leg r_A, L from |rbar_S,j - r_A| = L + q_j (PlanarPointOnGrowingCircle), rbar_S,j
//   the joint R_j s + p_j in {O_i}; then A back in {S} (Eq. 16), in the plane: n.A = d.
//   3 free parameters.
// Stage "limb-refinement" (optional, not in the seed), after planar-legs: all nine parameters
//   of a limb from both residuals at once (PointOnPlane over n, d, s and PointOnGrowingSphere
//   over s, A, L), with A moving in the plane step 2 found (its component along n is d's);
//   A is then put back into the refined plane, a second-order change of the leg lengths.

#include <memory>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/mechanisms/rps3/rps3_geometry.h"

namespace pkmcal::rps3 {

inline constexpr const char* kLegPlanesStage = "leg-planes";
inline constexpr const char* kPlanarLegsStage = "planar-legs";
inline constexpr const char* kLimbRefinementStage = "limb-refinement";

std::unique_ptr<CalibrationPlan> MakeRps3CalibrationPlan(const Rps3Geometry& start,
                                                         std::shared_ptr<const MeasurementSet> data,
                                                         const CalibrationOptions& options);

/// The geometry the blocks "limb<i>.n", ".A", ".s", ".L" describe: of a plan's parameters (its
/// ".d" blocks are implied by n.A) or of Rps3Mechanism::Parameters().
Rps3Geometry GeometryFromParameters(const ParameterStore& parameters);

}  // namespace pkmcal::rps3
