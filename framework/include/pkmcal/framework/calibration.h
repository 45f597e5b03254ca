#pragma once
// Calibration of any mechanism: its plan, run with an optimizer, and the identified machine.

#include <memory>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/optimizer.h"

namespace pkmcal {

struct Calibration {
  CalibrationResult result;
  std::unique_ptr<Mechanism> identified;  ///< in the frames {S}, {T} of the data
};

/// Identifies the machine measured in `data`, starting from `start` (usually the nominal
/// machine). Throws DegenerateDataError, PlanError or Error with a one-line message.
Calibration Calibrate(const Mechanism& start, std::shared_ptr<const MeasurementSet> data,
                      const Optimizer& optimizer, const CalibrationOptions& options = {},
                      const PlanRunOptions& run_options = {});

}  // namespace pkmcal
