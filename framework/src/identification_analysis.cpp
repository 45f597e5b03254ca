#include "pkmcal/framework/identification_analysis.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

namespace pkmcal {

IdentificationAnalysis AnalyzeIdentification(const LeastSquaresProblem& problem,
                                             AnalysisDetail detail) {
  const bool full = detail == AnalysisDetail::kFull;
  IdentificationAnalysis analysis;
  if (full) analysis.parameter_names = problem.TangentNames();
  // The normal equations at the current point (the Jacobian itself is never needed).
  const LeastSquaresProblem::NormalRef equations = problem.NormalEquationsInPlace();
  const Eigen::VectorXd& r = equations.residuals;
  const int m = problem.NumResiduals(), n = problem.TangentSize();
  analysis.num_residuals = m;
  const double inf = std::numeric_limits<double>::infinity();
  if (n == 0) return analysis;

  // Singular values of J are the square roots of the normal matrix's eigenvalues.
  const Eigen::MatrixXd& normal = equations.normal;
  if (full) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> raw(normal, Eigen::EigenvaluesOnly);
    analysis.singular_values = raw.eigenvalues().reverse().cwiseMax(0.0).cwiseSqrt();
    const double smax = analysis.singular_values[0];
    const double smin = m >= n ? analysis.singular_values[n - 1] : 0.0;
    analysis.condition = smin > 0 ? smax / smin : inf;
  }

  // Rank on the column-scaled problem: the columns mix metres and radians. Eigenvalues only
  // here; the eigenvectors are needed only to name a null space.
  const Eigen::VectorXd norms = normal.diagonal().cwiseSqrt();
  Eigen::VectorXd inverse_norms(n);
  for (int k = 0; k < n; ++k) inverse_norms[k] = norms[k] > 0 ? 1.0 / norms[k] : 0.0;
  const Eigen::MatrixXd scaled = inverse_norms.asDiagonal() * normal * inverse_norms.asDiagonal();
  if (!full && m >= n && (norms.array() > 0.0).all()) {
    // The check before a solve, which nearly always passes: an upper bound of the scaled
    // condition from one Cholesky factorisation instead of the eigenvalues. With S's unit
    // diagonal, lambda_max <= trace(S) = n and 1 / lambda_min <= trace(S^-1) = |L^-1|_F^2, so
    // kappa(S) <= n |L^-1|_F^2, and kappa(J) = sqrt(kappa(S)). Far enough below the limit (a
    // tenth: there the eigenvalues' own round-off, ~1e-16 n of the largest, is far too small to
    // reach it) the problem is well determined, and that bound is what scaled_condition holds.
    const Eigen::LLT<Eigen::MatrixXd> cholesky(scaled);
    if (cholesky.info() == Eigen::Success) {
      Eigen::MatrixXd inverse_factor = Eigen::MatrixXd::Identity(n, n);
      cholesky.matrixL().solveInPlace(inverse_factor);
      const double bound = std::sqrt(n * inverse_factor.squaredNorm());
      if (bound <= 0.1 * kRankDeficientScaledCondition) {
        analysis.scaled_condition = bound;
        return analysis;
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> values(scaled, Eigen::EigenvaluesOnly);
  Eigen::VectorXd scaled_sv = values.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // ascending
  const double scaled_min = m >= n ? scaled_sv[0] : 0.0;
  analysis.scaled_condition = scaled_min > 0 ? scaled_sv[n - 1] / scaled_min : inf;
  analysis.rank_deficient = m < n || (norms.array() == 0.0).any() ||
                            !(analysis.scaled_condition <= kRankDeficientScaledCondition);
  if (analysis.rank_deficient) {
    if (!full) analysis.parameter_names = problem.TangentNames();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(scaled);
    scaled_sv = eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    std::vector<bool> named(n, false);
    for (int k = 0; k < n; ++k) named[k] = norms[k] == 0.0;
    for (int j = 0; j < n; ++j) {
      const bool null = m < n ? j < n - m : false;
      if (!null && scaled_sv[j] * kRankDeficientScaledCondition >= scaled_sv[n - 1]) continue;
      for (int k = 0; k < n; ++k) named[k] = named[k] || std::abs(eigen.eigenvectors()(k, j)) > 0.2;
    }
    for (int k = 0; k < n; ++k) {
      if (named[k]) analysis.null_space.push_back(analysis.parameter_names[k]);
    }
    if (full) analysis.std_dev = Eigen::VectorXd::Constant(n, inf);
    return analysis;
  }
  if (!full) return analysis;
  // Covariance s^2 (J^T J)^-1 in the tangent space: with the scaled normal matrix S = L L^T
  // (well conditioned, by the test above), diag(S^-1)_k = |column k of L^-1|^2.
  const double variance = m > n ? r.squaredNorm() / (m - n) : 0.0;
  const Eigen::LLT<Eigen::MatrixXd> cholesky(scaled);
  Eigen::MatrixXd inverse_factor = Eigen::MatrixXd::Identity(n, n);
  cholesky.matrixL().solveInPlace(inverse_factor);
  const Eigen::VectorXd scaled_variances = inverse_factor.colwise().squaredNorm().transpose();
  analysis.std_dev =
      (variance * scaled_variances).cwiseMax(0.0).cwiseSqrt().cwiseProduct(inverse_norms);
  return analysis;
}

}  // namespace pkmcal
