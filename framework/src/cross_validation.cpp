#include "pkmcal/framework/cross_validation.h"

#include <fmt/format.h>

#include <algorithm>
#include <vector>

#include "pkmcal/framework/error.h"

namespace pkmcal {
namespace {

// Rethrows `e` as its own class (as far as the callers distinguish them), its message
// prefixed.
[[noreturn]] void Rethrow(const Error& e, const std::string& prefix) {
  const std::string message = prefix + e.what();
  if (dynamic_cast<const DegenerateDataError*>(&e)) throw DegenerateDataError(message);
  if (dynamic_cast<const ConvergenceError*>(&e)) throw ConvergenceError(message);
  if (dynamic_cast<const PlanError*>(&e)) throw PlanError(message);
  if (dynamic_cast<const InputError*>(&e)) throw InputError(message);
  if (dynamic_cast<const InvalidValueError*>(&e)) throw InvalidValueError(message);
  if (dynamic_cast<const UsageError*>(&e)) throw UsageError(message);
  throw Error(message);
}

}  // namespace

MeasurementSet FoldRows(const MeasurementSet& data, int fold, int folds, bool held_out) {
  MeasurementSet rows;
  rows.source = data.source;
  rows.form = data.form;
  for (std::size_t i = 0; i < data.rows.size(); ++i) {
    if ((CrossValidationFold(i, folds) == fold) == held_out) rows.rows.push_back(data.rows[i]);
  }
  return rows;
}

CrossValidation CrossValidate(const MeasurementSet& data, int folds,
                              const CalibrateFunction& calibrate, bool require_sound) {
  const std::size_t n = data.rows.size();
  if (folds < 2 || static_cast<std::size_t>(folds) > n) {
    throw UsageError(fmt::format(
        "--cross-validate: {} folds for {} rows (from 2 to the number of rows)", folds, n));
  }
  CrossValidation result;
  result.folds = folds;
  std::vector<RowValidation> rows(n);
  for (int fold = 0; fold < folds; ++fold) {
    auto training = std::make_shared<MeasurementSet>(FoldRows(data, fold, folds, false));
    const MeasurementSet held_out = FoldRows(data, fold, folds, true);
    const std::string prefix =
        fmt::format("cross-validation fold {} of {} ({} training rows): ", fold + 1, folds,
                    training->rows.size());
    ValidationReport report;
    try {
      const Calibration calibration = calibrate(training);
      for (const StageReport& stage : calibration.result.stages) {
        for (const SubProblemReport& part : stage.parts) {
          if (part.summary.termination == Termination::kFailure) {
            throw ConvergenceError(fmt::format("stage '{}', {}: {}", stage.name, part.label,
                                               part.summary.TerminationText()));
          }
        }
      }
      if (require_sound) {
        if (const std::string fault = IdentifiedModelFault(*calibration.identified, *training);
            !fault.empty()) {
          throw ConvergenceError(fault);
        }
      }
      report = ValidateModel(*calibration.identified, held_out);
    } catch (const UsageError&) {
      throw;
    } catch (const Error& e) {
      Rethrow(e, prefix);
    }
    // Back to file order: the held-out rows are rows fold, fold + K, ...
    for (std::size_t k = 0; k < report.rows.size(); ++k) {
      rows[static_cast<std::size_t>(fold) + k * static_cast<std::size_t>(folds)] =
          std::move(report.rows[k]);
    }
  }
  ValidationReport& pooled = result.held_out;
  pooled.poses = static_cast<int>(n);
  std::vector<double> position, orientation, euler;
  for (RowValidation& row : rows) {
    if (row.converged) {
      position.push_back(row.error.position_m);
      orientation.push_back(row.error.orientation_rad);
      euler.push_back(row.error.euler_rad);
    } else {
      ++pooled.fk_failures;
    }
    pooled.rows.push_back(std::move(row));
  }
  if (!position.empty()) {
    pooled.position = ComputeStatistics(position);
    pooled.orientation = ComputeStatistics(orientation);
    pooled.euler = ComputeStatistics(euler);
  }
  return result;
}

}  // namespace pkmcal
