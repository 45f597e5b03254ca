#pragma once
// How well the data determine the parameters of a least-squares problem: singular values and
// condition of the identification Jacobian, parameter standard deviations, and the parameters
// in the null space when the problem is rank deficient.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pkmcal/framework/least_squares_problem.h"

namespace pkmcal {

struct IdentificationAnalysis {
  std::vector<std::string> parameter_names;  ///< one per tangent coordinate ("limb1.n[1]")
  Eigen::VectorXd singular_values;           ///< of J (tangent space), largest first
  double condition = 0.0;                    ///< sigma_max / sigma_min of J (inf if singular)
  double scaled_condition = 0.0;             ///< the same with J's columns scaled to unit norm
  /// Standard deviations sqrt(s^2 diag((J^T J)^-1)), s^2 = |r|^2 / (m - n): residual
  /// variance times the inverse normal matrix, in the tangent space (m or rad).
  Eigen::VectorXd std_dev;
  bool rank_deficient = false;
  /// When rank deficient: the parameters the data do not determine (the null space).
  std::vector<std::string> null_space;
  int num_residuals = 0;
};

/// With J's columns scaled to unit norm, a problem is rank deficient when the condition
/// exceeds this. The analysis works on the normal matrix J^T J (n x n, cheap for the small
/// problems of limb-wise calibration), whose round-off floor puts an exactly singular problem
/// near 1e8; well-posed calibration problems sit near 1e2-1e5.
inline constexpr double kRankDeficientScaledCondition = 1e7;

/// How much an analysis computes.
enum class AnalysisDetail {
  kFull,      ///< everything above
  kRankOnly,  ///< scaled_condition and rank_deficient (with the null space when deficient):
              ///< the check before solving; singular_values, condition and std_dev are left
              ///< empty, and parameter_names too unless the problem is rank deficient. A
              ///< problem that one Cholesky factorisation shows to be well determined gets an
              ///< upper bound of its scaled condition (at most a tenth of the limit) instead of
              ///< the exact value, without an eigendecomposition
};

/// Analyses the problem at its current point.
IdentificationAnalysis AnalyzeIdentification(const LeastSquaresProblem& problem,
                                             AnalysisDetail detail = AnalysisDetail::kFull);

}  // namespace pkmcal
