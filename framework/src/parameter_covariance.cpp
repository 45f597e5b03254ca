#include "pkmcal/framework/parameter_covariance.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <memory>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/residual_noise.h"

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

// Step in a measured pose's tangent coordinate (m or rad) for d(residuals)/d(pose).
constexpr double kPoseStep = 1e-6;

// d(residuals)/d(pose coordinate j of the residual's row), j = 0..5, of each part (its first
// residuals: the data's; the rest, priors, rest on no row), from the stage of the plan remade
// on poses moved in coordinate j, built from `before` with the parts' solved values put back.
// Empty matrices where the remade stage does not match.
std::vector<Eigen::MatrixXd> PoseDerivatives(const Stage& stage, const ParameterStore& before,
                                             const std::vector<SubProblem>& parts,
                                             const MeasurementSet& data, const Replan& replan) {
  std::vector<Eigen::MatrixXd> D(parts.size());
  std::vector<bool> ok(parts.size(), true);
  for (size_t l = 0; l < parts.size(); ++l) {
    D[l] = Eigen::MatrixXd::Zero(parts[l].problem->NumResiduals(), 6);
  }
  for (int j = 0; j < 6; ++j) {
    std::vector<Eigen::VectorXd> sides[2];
    for (int side = 0; side < 2; ++side) {
      auto moved = std::make_shared<MeasurementSet>(data);
      Vector6d delta = Vector6d::Zero();
      delta[j] = side == 0 ? kPoseStep : -kPoseStep;
      for (Measurement& row : moved->rows) row.pose = RetractPose(row.pose, delta);
      const std::unique_ptr<CalibrationPlan> plan = replan(moved);
      const Stage* remade = nullptr;
      if (plan) {
        for (const Stage& candidate : plan->stages()) {
          if (candidate.name == stage.name) remade = &candidate;
        }
      }
      if (!remade) return {};
      std::vector<SubProblem> rebuilt = remade->build(before);
      if (rebuilt.size() != parts.size()) return {};
      for (size_t l = 0; l < parts.size(); ++l) {
        for (const std::string& free : parts[l].problem->FreeBlocks()) {
          if (rebuilt[l].blocks->Has(free)) {
            rebuilt[l].blocks->Get(free).value = parts[l].blocks->Get(free).value;
          }
        }
        rebuilt[l].problem->Invalidate();
        Eigen::VectorXd r;
        rebuilt[l].problem->Evaluate(&r, nullptr);
        sides[side].push_back(std::move(r));
      }
    }
    for (size_t l = 0; l < parts.size(); ++l) {
      const Eigen::Index m = sides[0][l].size();
      if (m != sides[1][l].size() || m > D[l].rows()) {
        ok[l] = false;
        continue;
      }
      D[l].col(j).head(m) = (sides[0][l] - sides[1][l]) / (2.0 * kPoseStep);
    }
  }
  for (size_t l = 0; l < parts.size(); ++l) {
    if (!ok[l]) D[l].resize(0, 0);
  }
  return D;
}

}  // namespace

CovarianceTracker::CovarianceTracker(std::shared_ptr<const MeasurementSet> data, Replan replan,
                                     const PoseFormNoise& pose_form) {
  if (!data || !replan || data->rows.empty() ||
      data->rows.size() > static_cast<size_t>(kMaxSharedNoiseRows)) {
    return;
  }
  std::vector<Eigen::Matrix<double, 6, 6>> factors;
  // Pose-form rows (no reflector points): independent position and orientation noise,
  // diag(1, 1, 1, ratio, ratio, ratio) per unit position sigma (PoseFormNoise).
  const bool pose_rows = !data->rows.front().points;
  if (pose_rows) {
    const bool both = pose_form.sigma > 0.0 && pose_form.sigma_rad > 0.0;
    const double ratio = both                              ? pose_form.sigma_rad / pose_form.sigma
                         : pose_form.platform_radius > 0.0 ? 1.0 / pose_form.platform_radius
                                                           : 0.0;
    if (!(ratio > 0.0) || !std::isfinite(ratio)) return;  // no ratio: each part's own noise
    if (pose_form.sigma > 0.0) {
      declared_variance_ = pose_form.sigma * pose_form.sigma;
    } else if (pose_form.sigma_rad > 0.0) {
      declared_variance_ = std::pow(pose_form.sigma_rad / ratio, 2);
    }
    Eigen::Matrix<double, 6, 6> unit = Eigen::Matrix<double, 6, 6>::Identity();
    unit.bottomRightCorner<3, 3>() *= ratio;
    factors.assign(data->rows.size(), unit);
  }
  for (const Measurement& row : data->rows) {
    if (pose_rows) {
      if (row.points) return;  // mixed rows: each part's own noise
      continue;
    }
    // Rows with their reflector points (points form, or simulated): the pose noise of a row
    // follows from one tracker sigma.
    if (!row.points) return;
    PoseCovariance unit;
    try {
      unit = MeasuredPoseCovariance(row, MeasurementForm::kPoints, TrackerNoise{1.0, 0.0});
    } catch (const std::exception&) {
      return;  // a degenerate reflector triangle: no pose noise model
    }
    // L L^T = unit through its eigen decomposition (positive semi-definite).
    const Eigen::SelfAdjointEigenSolver<PoseCovariance> eigen(unit);
    if (eigen.info() != Eigen::Success) return;
    factors.push_back(eigen.eigenvectors() *
                      eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal());
  }
  data_ = std::move(data);
  replan_ = std::move(replan);
  row_factor_ = std::move(factors);
  shared_sources_ = 6 * static_cast<int>(row_factor_.size());
  sources_ = shared_sources_;
}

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
  for (size_t l = 0; l < parts.size(); ++l) {
    solved.push_back(Linearise(parts[l], l < variances.size() ? variances[l] : -1.0));
  }
  // The parts whose noise is their rows' pose noise (the shared sources): usable, no given
  // variance, every data residual on a row.
  const int rows = data_ ? static_cast<int>(data_->rows.size()) : 0;
  std::vector<Eigen::MatrixXd> pose_derivative;
  if (rows > 0) pose_derivative = PoseDerivatives(stage, before, parts, *data_, replan_);
  std::vector<std::vector<int>> row_of(parts.size());
  std::vector<bool> shared(parts.size(), false);
  for (size_t l = 0; l < parts.size() && !pose_derivative.empty(); ++l) {
    const Eigen::MatrixXd& D = pose_derivative[l];
    const bool given = l < variances.size() && variances[l] >= 0.0;
    if (!solved[l].usable || given || D.rows() != solved[l].J.rows()) continue;
    row_of[l] = parts[l].problem->ResidualRows(rows);
    bool on_rows = static_cast<Eigen::Index>(row_of[l].size()) == D.rows();
    for (Eigen::Index i = 0; i < D.rows() && on_rows; ++i) {
      if (row_of[l][static_cast<size_t>(i)] < 0 && D.row(i).squaredNorm() > 0.0) on_rows = false;
    }
    shared[l] = on_rows;
  }
  int own_sources = 0;
  for (size_t l = 0; l < parts.size(); ++l) {
    if (solved[l].usable && !shared[l]) own_sources += parts[l].problem->TangentSize();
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
    const Eigen::MatrixXd Jt_dr_dP = s.J.transpose() * dr_dP[l];  // n x inherited
    theta_factor.leftCols(sources_) = -s.normal_inverse * Jt_dr_dP * inherited_factor;
    if (shared[l]) {
      // K L over the shared sources, row by row (x_i: residual i per unit pose noise of its
      // row): J^T K L (n x shared sources), and the expected |r|^2 per unit tracker variance,
      // r = (I - H) X, X = K L + dr/dP F_P, without forming X (m x sources):
      // |(I - H) X|^2 = |X|^2 - tr((J^T X)^T (J^T J)^-1 (J^T X)).
      const int shared_sources = shared_sources_;
      Eigen::MatrixXd JtKL = Eigen::MatrixXd::Zero(n, shared_sources);
      const Eigen::MatrixXd F = inherited_factor.leftCols(shared_sources);
      double own_norm = 0, cross = 0;
      for (Eigen::Index i = 0; i < s.J.rows(); ++i) {
        const int row = row_of[l][static_cast<size_t>(i)];
        if (row < 0) continue;
        const Eigen::Matrix<double, 1, 6> x =
            s.root_weights[i] * pose_derivative[l].row(i) * row_factor_[static_cast<size_t>(row)];
        JtKL.middleCols(6 * row, 6) += s.J.row(i).transpose() * x;
        own_norm += x.squaredNorm();
        if (inherited_rows > 0) cross += x.dot(dr_dP[l].row(i) * F.middleCols(6 * row, 6));
      }
      const double inherited_norm =
          inherited_rows > 0 ? ((dr_dP[l].transpose() * dr_dP[l]) * F).cwiseProduct(F).sum() : 0.0;
      const Eigen::MatrixXd Y = JtKL + Jt_dr_dP * F;
      Moment moment;
      moment.expected =
          own_norm + 2.0 * cross + inherited_norm - (s.normal_inverse * Y).cwiseProduct(Y).sum();
      moment.expected_own = own_norm - (s.normal_inverse * JtKL).cwiseProduct(JtKL).sum();
      Eigen::VectorXd r;
      part.problem->Evaluate(&r, nullptr);
      moment.squared_norm = s.root_weights.cwiseProduct(r).squaredNorm();
      moment.dof = static_cast<double>(s.J.rows() - n);
      moments_.push_back(moment);
      theta_factor.leftCols(shared_sources) -= s.normal_inverse * JtKL;
    } else {
      theta_factor.middleCols(own_offset, n) = s.own;
      own_offset += n;
    }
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

double CovarianceTracker::SharedNoiseVariance() const {
  // Each part's |r|^2 / E|r|^2 per unit variance is an unbiased estimate of the variance;
  // they are averaged with weights dof * (own share)^2: the residuals' noise of their own
  // rows has about dof degrees of freedom, what they inherit (the earlier estimates' error)
  // only as many as those estimates have, and where it dominates the ratio scatters widely.
  double sum = 0, weights = 0;
  for (const Moment& moment : moments_) {
    if (!(moment.expected > 0.0) || moment.dof <= 0.0) continue;
    const double share = std::clamp(moment.expected_own / moment.expected, 0.0, 1.0);
    const double weight = moment.dof * share * share;
    sum += weight * moment.squared_norm / moment.expected;
    weights += weight;
  }
  const double variance = weights > 0.0 ? sum / weights : 0.0;
  return variance;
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
  // The shared sources are per unit tracker noise: scaled by the noise the residuals show.
  factor.leftCols(shared_sources_) *=
      std::sqrt(declared_variance_ >= 0.0 ? declared_variance_ : SharedNoiseVariance());
  result.matrix = factor * factor.transpose();
  return result;
}

}  // namespace pkmcal
