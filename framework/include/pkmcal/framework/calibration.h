#pragma once
// Calibration of any mechanism: its plan, run with an optimizer, and the identified machine.

#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/optimizer.h"

namespace pkmcal {

struct Calibration {
  CalibrationResult result;
  std::unique_ptr<Mechanism> identified;  ///< in the frames {S}, {T} of the data
  /// Blocks of the plan that no stage identifies, kept at the start's values
  /// (BlocksNotIdentified, identifiability.h): what the data cannot determine. The actuator
  /// gains, identified only with CalibrationOptions::gains, are not listed.
  std::vector<std::string> not_identified;
};

/// A residual at a sub-problem's start above this many machine sizes (base and platform
/// radii together) is a bad value in the data, not a measurement error.
inline constexpr double kAbsurdErrorInSizes = 1e3;

/// Identifies the machine measured in `data`, starting from `start` (usually the nominal
/// machine). Throws DegenerateDataError, PlanError or Error with a one-line message, and
/// InputError naming the row for a non-finite residual, or one above kAbsurdErrorInSizes
/// machine sizes (or run_options.absurd_residual, if smaller), at a sub-problem's start.
/// Bad residuals name their row from `data` unless run_options.data is set.
Calibration Calibrate(const Mechanism& start, std::shared_ptr<const MeasurementSet> data,
                      const Optimizer& optimizer, const CalibrationOptions& options = {},
                      const PlanRunOptions& run_options = {});

/// Why `identified` is no sound result of a calibration on `data`, the rows it was identified
/// from: it fails forward kinematics on one of them, or misses one's measured position by more
/// than the machine's size. Empty when neither.
std::string IdentifiedModelFault(const Mechanism& identified, const MeasurementSet& data);

}  // namespace pkmcal
