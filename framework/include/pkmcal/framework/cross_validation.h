#pragma once
// K-fold cross-validation of a calibration (`calibrate --cross-validate K`): an estimate of
// the held-out errors from the identification file alone.
//
// Folds are deterministic: the data row of 0-based index i (file order, comments and header
// not counted) is in fold (i mod K); folds are numbered 1..K in messages, fold k holding rows
// k, k + K, k + 2K, ... (1-based). For each fold the calibration runs on the other K - 1
// folds' rows and the model it identifies is validated on the fold's rows. Every row is held
// out exactly once; its errors are those of the model that did not see it, and the
// statistics are over all rows pooled.

#include <functional>
#include <memory>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/pose_error.h"

namespace pkmcal {

/// The 0-based fold of the 0-based data row `row`.
inline int CrossValidationFold(std::size_t row, int folds) {
  return static_cast<int>(row % static_cast<std::size_t>(folds));
}

/// The rows of `data` in 0-based fold `fold` (held_out) or in every other fold (!held_out),
/// in file order, with their ids and lines.
MeasurementSet FoldRows(const MeasurementSet& data, int fold, int folds, bool held_out);

struct CrossValidation {
  int folds = 0;
  /// Every row of the data in file order, each validated on the model of the fold that held
  /// it out; statistics over all of them.
  ValidationReport held_out;
};

/// Calibrates one training set (the caller's whole calibration: mechanism, optimizer,
/// options).
using CalibrateFunction =
    std::function<Calibration(std::shared_ptr<const MeasurementSet> training)>;

/// Runs the K calibrations. Throws UsageError for K outside [2, rows]. A fold whose
/// calibration fails (degenerate training data, a sub-problem that failed or, with
/// `require_sound`, an identified model that cannot assemble its training rows) throws the
/// same error class with the message prefixed by "cross-validation fold k of K (N training
/// rows): ".
CrossValidation CrossValidate(const MeasurementSet& data, int folds,
                              const CalibrateFunction& calibrate, bool require_sound = true);

}  // namespace pkmcal
