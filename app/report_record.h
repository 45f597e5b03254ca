#pragma once
// What `calibrate --report` records for `pkmcal report` (docs/report.md): the identified
// blocks with their nominal (start) and identified values, and every row's residual norm per
// stage and limb at the final estimate.

#include <memory>
#include <nlohmann/json.hpp>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"

namespace pkmcal::app {

/// Adds `parameters` and `residuals` to `report`. The residuals are those of the plan built on
/// all of `data` (rows left out by --robust included) evaluated at `result`'s parameters.
void AddParametersAndResiduals(const Mechanism& start,
                               const std::shared_ptr<const MeasurementSet>& data,
                               const CalibrationOptions& options, const CalibrationResult& result,
                               nlohmann::json& report);

}  // namespace pkmcal::app
