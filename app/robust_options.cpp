#include "robust_options.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "pkmcal/framework/error.h"

namespace pkmcal::app {

std::shared_ptr<const RobustLoss> CheckRobustRequest(const RobustRequest& request) {
  if (request.loss.empty() && request.loss_scale.empty()) return nullptr;
  if (request.loss.empty()) throw UsageError("--loss-scale needs --loss NAME");
  if (request.robust) {
    throw UsageError(
        "--robust and --loss exclude each other (--robust chooses its own losses: "
        "docs/robust.md)");
  }
  const std::vector<std::string> names = RobustLossNames();
  if (std::find(names.begin(), names.end(), request.loss) == names.end()) {
    // MakeRobustLoss's message lists the valid names.
    (void)MakeRobustLoss(request.loss, 1.0);
  }
  if (request.loss_scale.empty()) {
    throw UsageError(fmt::format("--loss {} needs --loss-scale S (metres)", request.loss));
  }
  const std::string& text = request.loss_scale;
  char* end = nullptr;
  errno = 0;
  const double scale = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(scale) ||
      scale <= 0.0) {
    throw UsageError(fmt::format("--loss-scale: '{}' is not a finite number > 0 (metres)", text));
  }
  return MakeRobustLoss(request.loss, scale);
}

RobustOutcome CalibrateAsRequested(const RobustRequest& request,
                                   const std::shared_ptr<const RobustLoss>& loss,
                                   const Mechanism& start,
                                   const std::shared_ptr<const MeasurementSet>& data,
                                   const Optimizer& optimizer, const CalibrationOptions& options,
                                   const PlanRunOptions& run_options) {
  RobustOutcome outcome;
  const int rows = static_cast<int>(data->rows.size());
  if (request.robust) {
    RobustCalibration robust = CalibrateRobust(start, data, optimizer, options, run_options);
    outcome.calibration = std::move(robust.calibration);
    outcome.screened = true;
    outcome.outliers = std::move(robust.outliers);
    outcome.rows_used = robust.rows_used;
    return outcome;
  }
  PlanRunOptions run = run_options;
  if (loss) {
    run.loss = [loss](const std::string&, int) { return loss; };
  }
  outcome.calibration = Calibrate(start, data, optimizer, options, run);
  if (loss) {
    outcome.screened = true;
    outcome.outliers = LowWeightRows(outcome.calibration.result, *data);
    outcome.rows_used = rows;
  }
  return outcome;
}

nlohmann::json OutliersJson(const std::vector<RowOutlier>& outliers) {
  nlohmann::json array = nlohmann::json::array();
  for (const RowOutlier& o : outliers) {
    array.push_back({{"id", o.id},
                     {"line", o.line},
                     {"stage", o.stage},
                     {"limb", o.limb},
                     {"residual_m", o.residual}});
  }
  return array;
}

std::string OutlierLine(const RobustRequest& request, const RobustOutcome& outcome, int rows) {
  if (!outcome.screened) return {};
  std::string named;
  for (size_t k = 0; k < outcome.outliers.size(); ++k) {
    const RowOutlier& o = outcome.outliers[k];
    named += fmt::format("{}'{}' (line {}, {} limb {}, {:.3g} m)", k ? ", " : "", o.id, o.line,
                         o.stage, o.limb, o.residual);
  }
  const std::string what = request.robust ? "--robust" : fmt::format("--loss {}", request.loss);
  if (outcome.outliers.empty()) {
    return fmt::format("pkmcal: {}: no outliers among {} rows; the estimate rests on {} rows", what,
                       rows, outcome.rows_used);
  }
  return fmt::format("pkmcal: {}: {} of {} rows are outliers{}: {}; the estimate rests on {} rows",
                     what, outcome.outliers.size(), rows,
                     request.robust ? " (left out)" : " (weight below 0.1)", named,
                     outcome.rows_used);
}

}  // namespace pkmcal::app
