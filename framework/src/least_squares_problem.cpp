#include "pkmcal/framework/least_squares_problem.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pkmcal/framework/error.h"

namespace pkmcal {

void LeastSquaresProblem::AddTerm(std::shared_ptr<const Constraint> constraint,
                                  const std::vector<std::string>& block_names) {
  std::vector<ParameterBlock*> blocks;
  blocks.reserve(block_names.size());
  for (size_t k = 0; k < block_names.size(); ++k) {
    if (!store_->Has(block_names[k])) {
      const std::vector<std::string> roles = constraint->BlockRoles();
      throw Error(fmt::format("constraint {} needs block '{}' ({}), which no stage provides",
                              constraint->Name(), block_names[k],
                              k < roles.size() ? roles[k] : "?"));
    }
    blocks.push_back(&store_->Get(block_names[k]));
  }
  AddTermOnBlocks(std::move(constraint), blocks);
}

void LeastSquaresProblem::AddTermOnBlocks(std::shared_ptr<const Constraint> constraint,
                                          const std::vector<ParameterBlock*>& blocks) {
  const std::vector<int> sizes = constraint->BlockSizes();
  if (sizes.size() != blocks.size()) {
    throw Error(fmt::format("constraint {} reads {} blocks, {} given", constraint->Name(),
                            sizes.size(), blocks.size()));
  }
  Term term;
  term.constraint = std::move(constraint);
  term.blocks = blocks;
  for (size_t k = 0; k < sizes.size(); ++k) {
    if (blocks[k]->value.size() != sizes[k]) {
      const std::vector<std::string> roles = term.constraint->BlockRoles();
      throw Error(fmt::format(
          "constraint {}: block '{}' ({}) has {} values, expected {}", term.constraint->Name(),
          blocks[k]->name, k < roles.size() ? roles[k] : "?", blocks[k]->value.size(), sizes[k]));
    }
  }
  cache_.valid = false;
  num_residuals_ += term.constraint->NumResiduals();
  if (!terms_dirty_) IndexTerm(term);
  terms_.push_back(std::move(term));
}

void LeastSquaresProblem::SetFree(const std::string& block_name) {
  if (std::find(free_names_.begin(), free_names_.end(), block_name) != free_names_.end()) return;
  free_blocks_.push_back(&store_->Get(block_name));
  free_names_.push_back(block_name);
  Reindex();
}

void LeastSquaresProblem::SetFixed(const std::string& block_name) {
  const auto it = std::find(free_names_.begin(), free_names_.end(), block_name);
  if (it == free_names_.end()) return;
  free_blocks_.erase(free_blocks_.begin() + (it - free_names_.begin()));
  free_names_.erase(it);
  Reindex();
}

void LeastSquaresProblem::Reindex() {
  free_offsets_.clear();
  tangent_size_ = 0;
  for (const ParameterBlock* block : free_blocks_) {
    free_offsets_.push_back(tangent_size_);
    tangent_size_ += block->manifold->TangentSize();
  }
  terms_dirty_ = true;  // terms are re-indexed by the next evaluation
  cache_.valid = false;
}

void LeastSquaresProblem::IndexTerm(Term& term) const {
  term.tangent_offsets.assign(term.blocks.size(), -1);
  term.free_index.assign(term.blocks.size(), -1);
  max_blocks_per_term_ = std::max(max_blocks_per_term_, static_cast<int>(term.blocks.size()));
  for (size_t k = 0; k < term.blocks.size(); ++k) {
    max_jacobian_size_ =
        std::max(max_jacobian_size_,
                 static_cast<int>(term.constraint->NumResiduals() * term.blocks[k]->value.size()));
    for (size_t f = 0; f < free_blocks_.size(); ++f) {
      if (free_blocks_[f] == term.blocks[k]) {
        term.tangent_offsets[k] = free_offsets_[f];
        term.free_index[k] = static_cast<int>(f);
      }
    }
  }
}

std::vector<std::string> LeastSquaresProblem::TangentNames() const {
  std::vector<std::string> names;
  for (const ParameterBlock* block : free_blocks_) {
    const int n = block->manifold->TangentSize();
    for (int k = 0; k < n; ++k) {
      names.push_back(n == 1 ? block->name : fmt::format("{}[{}]", block->name, k + 1));
    }
  }
  return names;
}

void LeastSquaresProblem::Evaluate(Eigen::VectorXd* residuals, Eigen::MatrixXd* J) const {
  if (J) {
    const EvaluationRef evaluation = EvaluateInPlace();
    *residuals = evaluation.residuals;
    *J = evaluation.jacobian;
    return;
  }
  if (!cache_.valid) {  // residuals only: the remembered Jacobian, if any, is stale now
    EvaluateUncached(&cache_.residuals, nullptr);
    cache_.valid = true;
    cache_.has_jacobian = false;
    ++cache_.generation;
  }
  *residuals = cache_.residuals;
}

LeastSquaresProblem::EvaluationRef LeastSquaresProblem::EvaluateInPlace() const {
  if (!cache_.valid || !cache_.has_jacobian) {
    EvaluateUncached(&cache_.residuals, &cache_.jacobian);
    cache_.valid = true;
    cache_.has_jacobian = true;
    ++cache_.generation;
  }
  return {cache_.residuals, cache_.jacobian};
}

const Eigen::MatrixXd& LeastSquaresProblem::NormalMatrixInPlace() const {
  const Eigen::MatrixXd& J = EvaluateInPlace().jacobian;
  if (cache_.normal_generation != cache_.generation) {
    cache_.normal = NormalMatrix(J);
    cache_.normal_generation = cache_.generation;
  }
  return cache_.normal;
}

void LeastSquaresProblem::EvaluateUncached(Eigen::VectorXd* residuals, Eigen::MatrixXd* J) const {
  if (terms_dirty_) {
    for (Term& term : terms_) IndexTerm(term);
    terms_dirty_ = false;
  }
  residuals->resize(num_residuals_);
  if (J) J->setZero(num_residuals_, tangent_size_);
  // Per-block ambient-to-tangent maps, once per evaluation; one scratch Jacobian per block
  // slot, sized for the largest term.
  std::vector<Eigen::MatrixXd>& plus_jacobians = workspace_.plus_jacobians;
  std::vector<char>& plus_is_identity = workspace_.plus_is_identity;
  if (J) {
    plus_jacobians.resize(free_blocks_.size());
    plus_is_identity.resize(free_blocks_.size());
    for (size_t k = 0; k < free_blocks_.size(); ++k) {
      const ParameterBlock* block = free_blocks_[k];
      plus_jacobians[k] = block->manifold->PlusJacobian(block->value);
      const Eigen::MatrixXd& P = plus_jacobians[k];
      plus_is_identity[k] = P.rows() == P.cols() && P.isIdentity(0.0);
    }
  }
  std::vector<std::vector<double>>& scratch = workspace_.scratch;
  scratch.resize(max_blocks_per_term_);
  for (std::vector<double>& buffer : scratch) buffer.resize(max_jacobian_size_);
  std::vector<const double*>& values = workspace_.values;
  std::vector<double*>& jacobian_pointers = workspace_.jacobians;
  values.resize(max_blocks_per_term_);
  jacobian_pointers.resize(max_blocks_per_term_);
  int row = 0;
  for (const Term& term : terms_) {
    const int m = term.constraint->NumResiduals();
    for (size_t k = 0; k < term.blocks.size(); ++k) {
      values[k] = term.blocks[k]->value.data();
      jacobian_pointers[k] = (J && term.free_index[k] >= 0) ? scratch[k].data() : nullptr;
    }
    term.constraint->Evaluate(values.data(), residuals->data() + row, jacobian_pointers.data());
    if (J) {
      for (size_t k = 0; k < term.blocks.size(); ++k) {
        if (term.free_index[k] < 0) continue;
        // J(rows, tangent) += ambient (m x a, row-major) * P (a x t): the chain rule, by
        // hand (the blocks are tiny; a general matrix product costs more than the sums).
        const Eigen::MatrixXd& P = plus_jacobians[term.free_index[k]];
        const double* ambient = scratch[k].data();
        const int a = static_cast<int>(P.rows()), t = static_cast<int>(P.cols());
        const bool identity = plus_is_identity[term.free_index[k]];
        for (int c = 0; c < t; ++c) {
          double* column = J->col(term.tangent_offsets[k] + c).data() + row;
          if (identity) {
            for (int i = 0; i < m; ++i) column[i] += ambient[i * a + c];
            continue;
          }
          const double* p = P.col(c).data();
          for (int i = 0; i < m; ++i) {
            const double* a_row = ambient + i * a;
            double sum = 0.0;
            for (int j = 0; j < a; ++j) sum += a_row[j] * p[j];
            column[i] += sum;
          }
        }
      }
    }
    row += m;
  }
}

LeastSquaresProblem::ResidualOrigin LeastSquaresProblem::OriginOf(int index) const {
  int offset = 0;
  for (size_t t = 0; t < terms_.size(); ++t) {
    const int m = terms_[t].constraint->NumResiduals();
    if (index < offset + m) {
      return {static_cast<int>(t), index - offset, m, terms_[t].constraint->Name()};
    }
    offset += m;
  }
  throw std::out_of_range(fmt::format("residual {} of a problem with {}", index, offset));
}

double LeastSquaresProblem::Rms() const {
  Eigen::VectorXd r;
  Evaluate(&r, nullptr);
  return num_residuals_ > 0 ? std::sqrt(r.squaredNorm() / num_residuals_) : 0.0;
}

void LeastSquaresProblem::Plus(const Eigen::VectorXd& delta) {
  cache_.valid = false;
  for (size_t f = 0; f < free_blocks_.size(); ++f) {
    ParameterBlock& block = *free_blocks_[f];
    const int n = block.manifold->TangentSize();
    block.value = block.manifold->Plus(block.value, delta.segment(free_offsets_[f], n));
    if (block.lower) block.value = block.value.cwiseMax(*block.lower);
    if (block.upper) block.value = block.value.cwiseMin(*block.upper);
  }
}

std::vector<Eigen::VectorXd> LeastSquaresProblem::SaveState() const {
  std::vector<Eigen::VectorXd> state;
  for (const ParameterBlock* block : free_blocks_) state.push_back(block->value);
  return state;
}

void LeastSquaresProblem::RestoreState(const std::vector<Eigen::VectorXd>& state) {
  cache_.valid = false;
  for (size_t f = 0; f < free_blocks_.size(); ++f) free_blocks_[f]->value = state[f];
}

void LeastSquaresProblem::SetRowLoss(std::shared_ptr<const RobustLoss> loss, int rows) {
  if (loss && rows < 1) {
    throw std::invalid_argument(fmt::format("a loss over {} rows", rows));
  }
  loss_ = std::move(loss);
  loss_rows_ = loss_ ? rows : 0;
}

std::vector<int> LeastSquaresProblem::ResidualRows(int rows) const {
  std::vector<int> row_of(static_cast<size_t>(num_residuals_), -1);
  int offset = 0;
  for (const Term& term : terms_) {
    const int m = term.constraint->NumResiduals();
    if (rows > 0 && m % rows == 0) {
      const int per_row = m / rows;
      for (int i = 0; i < m; ++i) row_of[static_cast<size_t>(offset + i)] = i / per_row;
    }
    offset += m;
  }
  return row_of;
}

Eigen::VectorXd LeastSquaresProblem::RowSquaredNorms(const Eigen::VectorXd& r, int rows) const {
  Eigen::VectorXd s = Eigen::VectorXd::Zero(std::max(rows, 0));
  const std::vector<int> row_of = ResidualRows(rows);
  for (Eigen::Index i = 0; i < r.size() && i < static_cast<Eigen::Index>(row_of.size()); ++i) {
    if (row_of[static_cast<size_t>(i)] >= 0) s[row_of[static_cast<size_t>(i)]] += r[i] * r[i];
  }
  return s;
}

double LeastSquaresProblem::Cost(const Eigen::VectorXd& r) const {
  if (!loss_) return 0.5 * r.squaredNorm();
  const std::vector<int> row_of = ResidualRows(loss_rows_);
  const Eigen::VectorXd s = RowSquaredNorms(r, loss_rows_);
  double plain = 0.0;
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    if (row_of[static_cast<size_t>(i)] < 0) plain += r[i] * r[i];
  }
  double robust = 0.0;
  for (Eigen::Index k = 0; k < s.size(); ++k) robust += loss_->Rho(s[k]);
  return 0.5 * (robust + plain);
}

Eigen::VectorXd LeastSquaresProblem::RowWeights(const Eigen::VectorXd& r) const {
  if (!loss_) return Eigen::VectorXd::Ones(0);
  const Eigen::VectorXd s = RowSquaredNorms(r, loss_rows_);
  Eigen::VectorXd w(s.size());
  for (Eigen::Index k = 0; k < s.size(); ++k) w[k] = loss_->Weight(s[k]);
  return w;
}

Eigen::VectorXd LeastSquaresProblem::ResidualWeights(const Eigen::VectorXd& r) const {
  Eigen::VectorXd w = Eigen::VectorXd::Ones(r.size());
  if (!loss_) return w;
  const std::vector<int> row_of = ResidualRows(loss_rows_);
  const Eigen::VectorXd row_weights = RowWeights(r);
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    if (row_of[static_cast<size_t>(i)] >= 0) w[i] = row_weights[row_of[static_cast<size_t>(i)]];
  }
  return w;
}

double MeritRms(const LeastSquaresProblem& problem, const Eigen::VectorXd& r) {
  if (r.size() == 0) return 0.0;
  if (!problem.loss()) return std::sqrt(r.squaredNorm() / r.size());
  return std::sqrt(2.0 * problem.Cost(r) / r.size());
}

Eigen::MatrixXd NormalMatrix(const Eigen::MatrixXd& J) {
  const Eigen::Index m = J.rows(), n = J.cols();
  // Each column's rows from its first to its last nonzero: the terms of a problem are stacked
  // in row bands and a block appears in few of them, so most column pairs barely overlap.
  std::vector<Eigen::Index> first(n, m), last(n, 0);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double* column = J.col(j).data();
    Eigen::Index i = 0;
    while (i < m && column[i] == 0.0) ++i;
    first[j] = i;
    Eigen::Index k = m;
    while (k > i && column[k - 1] == 0.0) --k;
    last[j] = k;
  }
  Eigen::MatrixXd normal(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = j; i < n; ++i) {
      const Eigen::Index begin = std::max(first[i], first[j]), end = std::min(last[i], last[j]);
      normal(i, j) = normal(j, i) =
          begin < end
              ? J.col(i).segment(begin, end - begin).dot(J.col(j).segment(begin, end - begin))
              : 0.0;
    }
  }
  return normal;
}

}  // namespace pkmcal
