#pragma once
// `calibrate --robust` and `--loss NAME --loss-scale S` (docs/robust.md): checking the options,
// running the calibration they ask for, and what they add to the report and to stderr.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/robust_calibration.h"
#include "pkmcal/framework/robust_loss.h"

namespace pkmcal::app {

struct RobustRequest {
  bool robust = false;
  std::string loss, loss_scale;  // empty: not given
};

/// The loss asked for (null without --loss). Throws UsageError: an unknown name (listing the
/// valid ones), --loss without --loss-scale or the reverse, a scale that is no finite number
/// > 0, --robust with --loss.
std::shared_ptr<const RobustLoss> CheckRobustRequest(const RobustRequest& request);

/// The calibration with the request's options: CalibrateRobust for --robust, Calibrate with the
/// loss on every sub-problem for --loss, plain Calibrate otherwise. `outliers` and `rows_used`
/// are set for --robust and --loss (rows_used: every row for --loss).
struct RobustOutcome {
  Calibration calibration;
  bool screened = false;  ///< --robust or --loss: the report carries outliers and rows_used
  std::vector<RowOutlier> outliers;
  int rows_used = 0;
};
RobustOutcome CalibrateAsRequested(const RobustRequest& request,
                                   const std::shared_ptr<const RobustLoss>& loss,
                                   const Mechanism& start,
                                   const std::shared_ptr<const MeasurementSet>& data,
                                   const Optimizer& optimizer, const CalibrationOptions& options,
                                   const PlanRunOptions& run_options);

/// The report's `outliers` array (contract: id, line, stage, limb, residual_m).
nlohmann::json OutliersJson(const std::vector<RowOutlier>& outliers);

/// The one stderr line naming the outliers (empty when neither --robust nor --loss).
std::string OutlierLine(const RobustRequest& request, const RobustOutcome& outcome, int rows);

}  // namespace pkmcal::app
