#pragma once
// The calibration of the 6-UPS as a staged plan (framework/calibration_plan.h): the legs are
// independent kinematic chains between the measured frames {S} and {T}, so each is identified
// on its own, as the seed identifies each 3-PRS limb.
//
// Blocks, per leg k = 1..6: "leg<k>.a", ".b", ".L".
// Stage "leg-spheres", one sub-problem per leg: a, b, L from |R_j b + p_j - a| = L + q_j over
//   the rows j (PointOnGrowingSphere, b in the role of s); 7 free parameters. No direction is
//   exactly null when the poses vary in all six degrees of freedom, but two are weak: a and L
//   moved along the leg together (observable only through the change of the leg's direction
//   over the workspace, second order) and a and b moved along the leg together (observable
//   only through the platform's rotation). Those barely change the predicted poses.

#include <memory>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/mechanisms/ups6/ups6_geometry.h"

namespace pkmcal::ups6 {

inline constexpr const char* kLegSpheresStage = "leg-spheres";

/// `options.refine` adds nothing: the one stage already fits every parameter of a leg to its
/// only residual.
std::unique_ptr<CalibrationPlan> MakeUps6CalibrationPlan(const Ups6Geometry& start,
                                                         std::shared_ptr<const MeasurementSet> data,
                                                         const CalibrationOptions& options);

/// The geometry the blocks "leg<k>.a", ".b", ".L" describe (of a plan's parameters or of
/// Ups6Mechanism::Parameters()).
Ups6Geometry GeometryFromParameters(const ParameterStore& parameters);

}  // namespace pkmcal::ups6
