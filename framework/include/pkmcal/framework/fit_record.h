#pragma once
// What RunPlan keeps of each solved sub-problem for the fit verdict (fit_verdict.h): the data
// residuals at the solution with the row each comes from, and the parameters' correlations.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pkmcal/framework/least_squares_problem.h"

namespace pkmcal {

struct FitRecord {
  /// The data residuals at the solution (prior terms left out); empty, with no runs, when
  /// the record was made without them (RecordFit's `per_residual`: a sub-problem with
  /// inherited blocks, whose residuals the fit verdict leaves alone).
  Eigen::VectorXd residuals;
  /// A term's residuals stacked row by row: residuals [begin, end), `series[c]` the series
  /// of component c of each row's block, where row = (i - begin) / series.size().
  struct Run {
    int begin = 0, end = 0;
    std::vector<int> series;
  };
  /// The runs in residual order; a residual in none has no row and no series (-1). Held per
  /// term, not per residual (8 bytes a residual fewer at 10^6 rows).
  std::vector<Run> runs;
  /// Residual i's data row (0-based; -1 when its term does not stack its residuals row by
  /// row) and its series, one per (term, component within the row); -1 when it has none.
  int Row(Eigen::Index i) const;
  int Series(Eigen::Index i) const;
  int SeriesCount() const;  ///< 1 + the largest series number (0 if none)
  int parameters = 0;       ///< free tangent coordinates
  std::vector<std::string> parameter_names;
  /// Correlations of the free tangent coordinates (empty if the normal matrix is singular).
  Eigen::MatrixXd correlation;
  /// Blocks the residuals rest on that an earlier stage estimated and this sub-problem does
  /// not free (nor the user fix): their estimation errors are in the residuals, which the
  /// noise and trend tests therefore leave alone.
  std::vector<std::string> inherited;
  /// Per residual: its variance expected from the declared tracker noise (residual_noise.h);
  /// empty when no noise is declared.
  Eigen::VectorXd expected_variance;
};

/// The record of `problem` at its current point, whose first `data_residuals` residuals come
/// from the data's `data_rows` rows; without `per_residual` only the parameters' part
/// (no residuals and no runs).
FitRecord RecordFit(const LeastSquaresProblem& problem, int data_residuals, int data_rows,
                    bool per_residual = true);

}  // namespace pkmcal
