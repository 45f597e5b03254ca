#include "pkmcal/framework/parameter_covariance.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <memory>

#include "pkmcal/framework/calibration_plan.h"

namespace pkmcal {

int ParameterCovariance::IndexOf(const std::string& name) const {
  const auto it = std::find(parameters.begin(), parameters.end(), name);
  return it == parameters.end() ? -1 : static_cast<int>(it - parameters.begin());
}

namespace {

// The factor padded with zero columns to `columns` sources.
Eigen::MatrixXd Padded(const Eigen::MatrixXd& factor, int columns) {
  Eigen::MatrixXd padded = Eigen::MatrixXd::Zero(factor.rows(), columns);
  padded.leftCols(factor.cols()) = factor;
  return padded;
}

// Finite-difference step in a tangent coordinate (m or rad): central differences of smooth
// residuals, truncation ~h^2, round-off ~1e-16 / h.
constexpr double kInheritanceStep = 1e-6;

// One solved sub-problem, linearised at its solution.
struct Solved {
  const SubProblem* part = nullptr;
  Eigen::VectorXd root_weights;  // sqrt of the final IRLS weights (ones without a loss)
  Eigen::MatrixXd J;             // weighted
  Eigen::MatrixXd normal_inverse;
  Eigen::MatrixXd own;  // n x n: chol(s^2 (J^T J)^-1), zero if it fails
  bool usable = false;
};

Solved Linearise(const SubProblem& part, double given_variance) {
  Solved solved;
  solved.part = &part;
  const LeastSquaresProblem& problem = *part.problem;
  const int n = problem.TangentSize();
  if (n == 0) return solved;
  Eigen::VectorXd r;
  problem.Evaluate(&r, &solved.J);
  const int m = static_cast<int>(r.size());
  solved.root_weights = Eigen::VectorXd::Ones(m);
  if (problem.loss()) solved.root_weights = problem.ResidualWeights(r).cwiseMax(0.0).cwiseSqrt();
  r = solved.root_weights.cwiseProduct(r);
  solved.J = solved.root_weights.asDiagonal() * solved.J;
  if (m <= n) return solved;
  // (J^T J)^-1 on the column-scaled normal matrix (columns mix metres and radians).
  const Eigen::MatrixXd normal = solved.J.transpose() * solved.J;
  const Eigen::VectorXd norms = normal.diagonal().cwiseSqrt();
  if (!((norms.array() > 0.0).all())) return solved;
  const Eigen::VectorXd inv = norms.cwiseInverse();
  const Eigen::LLT<Eigen::MatrixXd> llt(inv.asDiagonal() * normal * inv.asDiagonal());
  if (llt.info() != Eigen::Success) return solved;
  solved.normal_inverse =
      inv.asDiagonal() * llt.solve(Eigen::MatrixXd::Identity(n, n)) * inv.asDiagonal();
  const double variance = given_variance >= 0.0 ? given_variance : r.squaredNorm() / (m - n);
  const Eigen::LLT<Eigen::MatrixXd> own(variance * solved.normal_inverse);
  solved.own =
      own.info() == Eigen::Success ? Eigen::MatrixXd(own.matrixL()) : Eigen::MatrixXd::Zero(n, n);
  solved.usable = true;
  return solved;
}

// The written blocks' values after `part` writes `solved` back into a copy of `before`.
std::vector<Eigen::VectorXd> WrittenValues(const SubProblem& part, const ParameterStore& solved,
                                           const ParameterStore& before,
                                           const std::vector<std::string>& written) {
  std::unique_ptr<ParameterStore> out = CopyStore(before);
  part.write_back(solved, *out);
  std::vector<Eigen::VectorXd> values;
  for (const std::string& name : written) values.push_back(out->Get(name).value);
  return values;
}

// Stacks the tangent differences of written values (on `before`'s manifolds, at `at`).
Eigen::VectorXd Difference(const std::vector<Eigen::VectorXd>& plus,
                           const std::vector<Eigen::VectorXd>& minus,
                           const std::vector<Eigen::VectorXd>& at, const ParameterStore& before,
                           const std::vector<std::string>& written, int rows) {
  Eigen::VectorXd d(rows);
  int row = 0;
  for (size_t c = 0; c < written.size(); ++c) {
    const Manifold& manifold = *before.Get(written[c]).manifold;
    const int t = manifold.TangentSize();
    d.segment(row, t) = manifold.Minus(plus[c], at[c]) - manifold.Minus(minus[c], at[c]);
    row += t;
  }
  return d / (2 * kInheritanceStep);
}

}  // namespace

void CovarianceTracker::AddStage(const Stage& stage, const ParameterStore& before,
                                 const std::vector<SubProblem>& parts,
                                 const std::vector<double>& variances) {
  // The earlier estimates this stage reads: their stacked factor F_P.
  std::vector<std::string> inherited;
  int inherited_rows = 0;
  for (const std::string& name : stage.consumes) {
    if (estimates_.count(name) && before.Has(name)) {
      inherited.push_back(name);
      inherited_rows += static_cast<int>(estimates_.at(name).factor.rows());
    }
  }
  Eigen::MatrixXd inherited_factor(inherited_rows, sources_);
  {
    int row = 0;
    for (const std::string& name : inherited) {
      const Eigen::MatrixXd& f = estimates_.at(name).factor;
      inherited_factor.middleRows(row, f.rows()) = Padded(f, sources_);
      row += static_cast<int>(f.rows());
    }
  }
  // The blocks the stage writes (per part: those of the plan among its produces).
  std::vector<std::string> written;
  int written_rows = 0;
  for (const std::string& name : stage.produces) {
    if (!before.Has(name)) continue;
    written.push_back(name);
    written_rows += before.Get(name).manifold->TangentSize();
  }
  std::vector<Solved> solved;
  int own_sources = 0;
  for (size_t l = 0; l < parts.size(); ++l) {
    const SubProblem& part = parts[l];
    solved.push_back(Linearise(part, l < variances.size() ? variances[l] : -1.0));
    if (solved.back().usable) own_sources += part.problem->TangentSize();
  }
  const int total = sources_ + own_sources;
  // Each part's written values at its solution.
  std::vector<std::vector<Eigen::VectorXd>> at(parts.size());
  std::vector<Eigen::MatrixXd> dr_dP(parts.size());
  std::vector<Eigen::MatrixXd> dG_dP(parts.size());
  for (size_t l = 0; l < parts.size(); ++l) {
    at[l] = WrittenValues(parts[l], *parts[l].blocks, before, written);
    dr_dP[l] = Eigen::MatrixXd::Zero(parts[l].problem->NumResiduals(), inherited_rows);
    dG_dP[l] = Eigen::MatrixXd::Zero(written_rows, inherited_rows);
  }
  // dr/dP and dG/dP: the stage rebuilt from the perturbed P, each part's solved free values
  // put back into its rebuilt blocks.
  int column = 0;
  for (const std::string& name : inherited) {
    const ParameterBlock& block = before.Get(name);
    const int t = block.manifold->TangentSize();
    for (int k = 0; k < t; ++k, ++column) {
      std::vector<Eigen::VectorXd> residuals[2];
      std::vector<std::vector<Eigen::VectorXd>> values[2];
      for (int side = 0; side < 2; ++side) {
        std::unique_ptr<ParameterStore> moved = CopyStore(before);
        Eigen::VectorXd delta = Eigen::VectorXd::Zero(t);
        delta[k] = side == 0 ? kInheritanceStep : -kInheritanceStep;
        moved->Get(name).value = block.manifold->Plus(block.value, delta);
        std::vector<SubProblem> rebuilt = stage.build(*moved);
        for (size_t l = 0; l < parts.size() && l < rebuilt.size(); ++l) {
          for (const std::string& free : parts[l].problem->FreeBlocks()) {
            if (rebuilt[l].blocks->Has(free)) {
              rebuilt[l].blocks->Get(free).value = parts[l].blocks->Get(free).value;
            }
          }
          Eigen::VectorXd r;
          rebuilt[l].problem->Evaluate(&r, nullptr);
          residuals[side].push_back(std::move(r));
          values[side].push_back(WrittenValues(rebuilt[l], *rebuilt[l].blocks, *moved, written));
        }
      }
      for (size_t l = 0; l < parts.size() && l < residuals[0].size(); ++l) {
        if (residuals[0][l].size() == dr_dP[l].rows() &&
            residuals[1][l].size() == dr_dP[l].rows()) {
          dr_dP[l].col(column) =
              solved[l].root_weights.size() == dr_dP[l].rows()
                  ? Eigen::VectorXd(
                        solved[l].root_weights.cwiseProduct(residuals[0][l] - residuals[1][l]) /
                        (2 * kInheritanceStep))
                  : Eigen::VectorXd((residuals[0][l] - residuals[1][l]) / (2 * kInheritanceStep));
        }
        dG_dP[l].col(column) =
            Difference(values[0][l], values[1][l], at[l], before, written, written_rows);
      }
    }
  }
  // Each part's written blocks, as functions of the noise sources: G_l's change.
  std::vector<Eigen::MatrixXd> part_factor(parts.size());
  int own_offset = sources_;
  for (size_t l = 0; l < parts.size(); ++l) {
    const SubProblem& part = parts[l];
    const Solved& s = solved[l];
    part_factor[l] = Eigen::MatrixXd::Zero(written_rows, total);
    part_factor[l].leftCols(sources_) = dG_dP[l] * inherited_factor;
    if (!s.usable) continue;
    const int n = part.problem->TangentSize();
    Eigen::MatrixXd theta_factor = Eigen::MatrixXd::Zero(n, total);
    theta_factor.leftCols(sources_) =
        -s.normal_inverse * (s.J.transpose() * dr_dP[l]) * inherited_factor;
    theta_factor.middleCols(own_offset, n) = s.own;
    own_offset += n;
    // dG/dtheta over the part's free tangent coordinates.
    Eigen::MatrixXd dG_dtheta = Eigen::MatrixXd::Zero(written_rows, n);
    int coordinate = 0;
    for (const std::string& free : part.problem->FreeBlocks()) {
      const ParameterBlock& block = part.blocks->Get(free);
      const int t = block.manifold->TangentSize();
      for (int k = 0; k < t; ++k, ++coordinate) {
        std::vector<Eigen::VectorXd> values[2];
        for (int side = 0; side < 2; ++side) {
          std::unique_ptr<ParameterStore> moved = CopyStore(*part.blocks);
          Eigen::VectorXd delta = Eigen::VectorXd::Zero(t);
          delta[k] = side == 0 ? kInheritanceStep : -kInheritanceStep;
          moved->Get(free).value = block.manifold->Plus(block.value, delta);
          values[side] = WrittenValues(part, *moved, before, written);
        }
        dG_dtheta.col(coordinate) =
            Difference(values[0], values[1], at[l], before, written, written_rows);
      }
    }
    part_factor[l] += dG_dtheta * theta_factor;
  }
  // A written block takes the factor of the part that writes it (whose write-back changes it,
  // or that frees it); a block no part writes keeps its own.
  int row = 0;
  for (size_t c = 0; c < written.size(); ++c) {
    const std::string& name = written[c];
    const int t = before.Get(name).manifold->TangentSize();
    int owner = -1;
    for (size_t l = 0; l < parts.size() && owner < 0; ++l) {
      const std::vector<std::string>& free = parts[l].problem->FreeBlocks();
      if ((at[l][c] - before.Get(name).value).norm() > 0.0 ||
          std::find(free.begin(), free.end(), name) != free.end()) {
        owner = static_cast<int>(l);
      }
    }
    if (owner >= 0) {
      Estimate estimate;
      for (int k = 0; k < t; ++k) estimate.names.push_back(fmt::format("{}[{}]", name, k + 1));
      estimate.factor = part_factor[static_cast<size_t>(owner)].middleRows(row, t);
      if (!estimates_.count(name)) order_.push_back(name);
      estimates_[name] = std::move(estimate);
    }
    row += t;
  }
  sources_ = total;
}

ParameterCovariance CovarianceTracker::Result() const {
  ParameterCovariance result;
  int rows = 0;
  for (const std::string& name : order_) rows += static_cast<int>(estimates_.at(name).names.size());
  Eigen::MatrixXd factor(rows, sources_);
  int row = 0;
  for (const std::string& name : order_) {
    const Estimate& estimate = estimates_.at(name);
    result.parameters.insert(result.parameters.end(), estimate.names.begin(), estimate.names.end());
    factor.middleRows(row, estimate.factor.rows()) = Padded(estimate.factor, sources_);
    row += static_cast<int>(estimate.factor.rows());
  }
  result.matrix = factor * factor.transpose();
  return result;
}

}  // namespace pkmcal
