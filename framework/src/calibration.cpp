#include "pkmcal/framework/calibration.h"

namespace pkmcal {

Calibration Calibrate(const Mechanism& start, std::shared_ptr<const MeasurementSet> data,
                      const Optimizer& optimizer, const CalibrationOptions& options,
                      const PlanRunOptions& run_options) {
  const std::unique_ptr<CalibrationPlan> plan = start.MakeCalibrationPlan(std::move(data), options);
  Calibration calibration;
  calibration.result = RunPlan(*plan, optimizer, run_options);
  calibration.identified = start.WithParameters(*calibration.result.parameters);
  return calibration;
}

}  // namespace pkmcal
