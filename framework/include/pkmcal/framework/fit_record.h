#pragma once
// What RunPlan keeps of each solved sub-problem for the fit verdict (fit_verdict.h): the data
// residuals at the solution with the row each comes from, and the parameters' correlations.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pkmcal/framework/least_squares_problem.h"

namespace pkmcal {

struct FitRecord {
  Eigen::VectorXd residuals;  ///< the data residuals at the solution (prior terms left out)
  /// Per residual: its data row (0-based; -1 when its term does not stack its residuals row
  /// by row) and its series, one per (term, component within the row).
  std::vector<int> row, series;
  int parameters = 0;  ///< free tangent coordinates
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
/// from the data's `data_rows` rows.
FitRecord RecordFit(const LeastSquaresProblem& problem, int data_residuals, int data_rows);

}  // namespace pkmcal
