#pragma once
// `calibrate --validate VAL.csv` and `calibrate --cross-validate K`: the held-out errors of a
// calibration, measured on a second file or estimated by K-fold cross-validation
// (pkmcal/framework/cross_validation.h), for the report and the readable output.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.h"
#include "pkmcal/framework/cross_validation.h"

namespace pkmcal::app {

struct HeldOutErrors {
  std::optional<ValidationReport> validation;       // --validate
  std::optional<CrossValidation> cross_validation;  // --cross-validate
};

/// `--cross-validate K` (0: not given) for a file of `rows` rows: a usage error outside
/// [2, rows].
void CheckCrossValidationFolds(int folds, std::size_t rows);

/// The identified model on `held_out` (if given; Error when forward kinematics converges on
/// none of its rows), and the K calibrations of options.cross_validate (if given) on the
/// folds of `data`, each run by `calibrate`; a fold that fails throws naming the fold.
HeldOutErrors EstimateHeldOutErrors(const Mechanism& identified, const MeasurementSet& data,
                                    const std::optional<MeasurementSet>& held_out,
                                    const CalibrateOptions& options,
                                    const CalibrateFunction& calibrate);

/// The report's keys `validation` (the `validate --json` object) and `cross_validation`
/// ({"folds", "poses", "fk_failures", "position_error_m", "orientation_error_rad",
/// "euler_error_rad"}), those that were asked for.
void AddHeldOutErrors(const HeldOutErrors& errors, nlohmann::json& report);

/// The same as readable tables, in `validate`'s format, after calibrate's table.
void PrintHeldOutErrors(const HeldOutErrors& errors, const CalibrateOptions& options);

}  // namespace pkmcal::app
