#pragma once
// The seed's two-step calibration of the 3-PRS as a staged plan (framework/calibration_plan.h).
//
// Blocks, per limb i = 1..3: "limb<i>.n" (S2), ".d", ".s", ".Q", ".qhat" (S2), ".l".
// Stage "limb-planes" (step 1, Eqs. 8-11), one sub-problem per limb: n, d, s from
//   n.(R_j s + p_j) = d over the rows j (PointOnPlane); 6 free parameters (n on S2).
// Stage "planar-linkages" (step 2, Eqs. 12-16), after limb-planes: in the limb plane's frame
//   {O_i} (Eq. 12), the planar PR linkage r_Q, phi, l from |r_Q + q_j qbar(phi) - rbar_S,j| = l
//   (PlanarPointOnSlidingCircle), rbar_S,j the joint R_j s + p_j in {O_i}; then Q and qhat
//   back in {S} (Eq. 16). 4 free parameters.
// Stage "limb-refinement" (optional, not in the seed), after planar-linkages: all ten
//   parameters of a limb from both residuals at once (PointOnPlane and PointOnSlidingSphere),
//   with Q and qhat kept in the plane found by step 2.

#include <memory>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/mechanisms/prs3/prs3_geometry.h"

namespace pkmcal::prs3 {

inline constexpr const char* kLimbPlanesStage = "limb-planes";
inline constexpr const char* kPlanarLinkagesStage = "planar-linkages";
inline constexpr const char* kLimbRefinementStage = "limb-refinement";

std::unique_ptr<CalibrationPlan> MakePrs3CalibrationPlan(const Prs3Geometry& start,
                                                         std::shared_ptr<const MeasurementSet> data,
                                                         const CalibrationOptions& options);

/// The geometry the plan's blocks describe.
Prs3Geometry GeometryFromParameters(const ParameterStore& parameters);

}  // namespace pkmcal::prs3
