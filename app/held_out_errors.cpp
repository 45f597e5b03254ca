#include "held_out_errors.h"

#include <fmt/format.h>

#include "pkmcal/framework/error.h"
#include "validation_output.h"

namespace pkmcal::app {

void CheckCrossValidationFolds(int folds, std::size_t rows) {
  if (folds == 0) return;
  if (folds < 2 || static_cast<std::size_t>(folds) > rows) {
    throw UsageError(fmt::format(
        "--cross-validate: {} folds for {} rows (K is from 2 to the number of rows)", folds, rows));
  }
}

HeldOutErrors EstimateHeldOutErrors(const Mechanism& identified, const MeasurementSet& data,
                                    const std::optional<MeasurementSet>& held_out,
                                    const CalibrateOptions& options,
                                    const CalibrateFunction& calibrate) {
  HeldOutErrors errors;
  if (held_out) {
    errors.validation = ValidateModel(identified, *held_out);
    if (!errors.validation->position) {
      throw Error(fmt::format(
          "{}: forward kinematics of the identified model converged for none of the {} rows",
          options.validate, errors.validation->poses));
    }
  }
  if (options.cross_validate != 0) {
    // The folds' calibrations share everything with the main one but their rows; their
    // models must be as sound as it (unless the user keeps unsound ones).
    errors.cross_validation =
        CrossValidate(data, options.cross_validate, calibrate, !options.keep_unconverged);
  }
  return errors;
}

void AddHeldOutErrors(const HeldOutErrors& errors, nlohmann::json& report) {
  if (errors.validation) report["validation"] = ValidationJson(*errors.validation, false);
  if (errors.cross_validation) {
    nlohmann::json cv = {{"folds", errors.cross_validation->folds}};
    cv.update(ValidationJson(errors.cross_validation->held_out, false));
    report["cross_validation"] = std::move(cv);
  }
}

void PrintHeldOutErrors(const HeldOutErrors& errors, const CalibrateOptions& options) {
  if (errors.validation) {
    fmt::print("held-out errors on {}: {} poses, {} forward-kinematics failures\n",
               options.validate, errors.validation->poses, errors.validation->fk_failures);
    PrintValidationTable(*errors.validation);
    PrintFkFailures(*errors.validation, options.validate);
  }
  if (errors.cross_validation) {
    const CrossValidation& cv = *errors.cross_validation;
    fmt::print(
        "cross-validated errors on {}, {} folds (data row i in fold i mod {}): {} poses, {} "
        "forward-kinematics failures\n",
        options.data, cv.folds, cv.folds, cv.held_out.poses, cv.held_out.fk_failures);
    PrintValidationTable(cv.held_out);
    PrintFkFailures(cv.held_out, options.data);
  }
}

}  // namespace pkmcal::app
