#include "pkmcal/framework/identification_analysis.h"

#include <Eigen/SVD>

#include <cmath>
#include <limits>

namespace pkmcal {

IdentificationAnalysis AnalyzeIdentification(const LeastSquaresProblem& problem) {
  IdentificationAnalysis analysis;
  analysis.parameter_names = problem.TangentNames();
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  problem.Evaluate(&r, &J);
  const int m = static_cast<int>(J.rows()), n = static_cast<int>(J.cols());
  analysis.num_residuals = m;
  const double inf = std::numeric_limits<double>::infinity();
  if (n == 0) return analysis;

  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  analysis.singular_values = svd.singularValues();
  const double smax = analysis.singular_values.size() ? analysis.singular_values[0] : 0.0;
  const double smin = m >= n ? analysis.singular_values[n - 1] : 0.0;
  analysis.condition = smin > 0 ? smax / smin : inf;

  // Rank on the column-scaled Jacobian: the columns mix metres and radians.
  Eigen::VectorXd norms = J.colwise().norm();
  Eigen::MatrixXd scaled = J;
  for (int k = 0; k < n; ++k) {
    if (norms[k] > 0) scaled.col(k) /= norms[k];
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> scaled_svd(scaled, Eigen::ComputeFullV);
  const Eigen::VectorXd& sv = scaled_svd.singularValues();
  const double scaled_min = m >= n ? sv[n - 1] : 0.0;
  analysis.scaled_condition = scaled_min > 0 ? sv[0] / scaled_min : inf;
  analysis.rank_deficient = m < n || (norms.array() == 0.0).any() ||
                            !(analysis.scaled_condition <= kRankDeficientScaledCondition);
  if (analysis.rank_deficient) {
    std::vector<bool> named(n, false);
    for (int k = 0; k < n; ++k) named[k] = norms[k] == 0.0;
    // Every right singular vector of a (near-)zero singular value spans the null space.
    for (int j = 0; j < n; ++j) {
      const double s = j < sv.size() ? sv[j] : 0.0;
      if (!(s * kRankDeficientScaledCondition < sv[0]) && j < std::min(m, n)) continue;
      const Eigen::VectorXd v = scaled_svd.matrixV().col(j);
      for (int k = 0; k < n; ++k) named[k] = named[k] || std::abs(v[k]) > 0.2;
    }
    for (int k = 0; k < n; ++k) {
      if (named[k]) analysis.null_space.push_back(analysis.parameter_names[k]);
    }
    analysis.std_dev = Eigen::VectorXd::Constant(n, inf);
    return analysis;
  }
  const double variance = m > n ? r.squaredNorm() / (m - n) : 0.0;
  const Eigen::MatrixXd covariance =
      variance * (J.transpose() * J).ldlt().solve(Eigen::MatrixXd::Identity(n, n));
  analysis.std_dev = covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  return analysis;
}

}  // namespace pkmcal
