#include "pkmcal/framework/least_squares_problem.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pkmcal/framework/error.h"

namespace pkmcal {

void LeastSquaresProblem::AddTerm(std::shared_ptr<const Constraint> constraint,
                                  const std::vector<std::string>& block_names) {
  const std::vector<int> sizes = constraint->BlockSizes();
  const std::vector<std::string> roles = constraint->BlockRoles();
  if (sizes.size() != block_names.size()) {
    throw Error(fmt::format("constraint {} reads {} blocks, {} given", constraint->Name(),
                            sizes.size(), block_names.size()));
  }
  Term term;
  term.constraint = std::move(constraint);
  for (size_t k = 0; k < sizes.size(); ++k) {
    if (!store_->Has(block_names[k])) {
      throw Error(fmt::format("constraint {} needs block '{}' ({}), which no stage provides",
                              term.constraint->Name(), block_names[k], roles[k]));
    }
    ParameterBlock& block = store_->Get(block_names[k]);
    if (block.value.size() != sizes[k]) {
      throw Error(fmt::format("constraint {}: block '{}' ({}) has {} values, expected {}",
                              term.constraint->Name(), block_names[k], roles[k],
                              block.value.size(), sizes[k]));
    }
    term.blocks.push_back(&block);
  }
  num_residuals_ += term.constraint->NumResiduals();
  terms_.push_back(std::move(term));
  Reindex();
}

void LeastSquaresProblem::SetFree(const std::string& block_name) {
  if (std::find(free_names_.begin(), free_names_.end(), block_name) != free_names_.end()) return;
  free_blocks_.push_back(&store_->Get(block_name));
  free_names_.push_back(block_name);
  Reindex();
}

void LeastSquaresProblem::Reindex() {
  free_offsets_.clear();
  tangent_size_ = 0;
  for (const ParameterBlock* block : free_blocks_) {
    free_offsets_.push_back(tangent_size_);
    tangent_size_ += block->manifold->TangentSize();
  }
  max_blocks_per_term_ = 0;
  max_jacobian_size_ = 0;
  for (Term& term : terms_) {
    term.tangent_offsets.assign(term.blocks.size(), -1);
    term.free_index.assign(term.blocks.size(), -1);
    max_blocks_per_term_ = std::max(max_blocks_per_term_, static_cast<int>(term.blocks.size()));
    for (size_t k = 0; k < term.blocks.size(); ++k) {
      max_jacobian_size_ =
          std::max(max_jacobian_size_, static_cast<int>(term.constraint->NumResiduals() *
                                                        term.blocks[k]->value.size()));
      for (size_t f = 0; f < free_blocks_.size(); ++f) {
        if (free_blocks_[f] == term.blocks[k]) {
          term.tangent_offsets[k] = free_offsets_[f];
          term.free_index[k] = static_cast<int>(f);
        }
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
  residuals->resize(num_residuals_);
  if (J) J->setZero(num_residuals_, tangent_size_);
  // Per-block ambient-to-tangent maps, once per evaluation; one scratch Jacobian per block
  // slot, sized for the largest term.
  std::vector<Eigen::MatrixXd> plus_jacobians;
  if (J) {
    for (const ParameterBlock* block : free_blocks_) {
      plus_jacobians.push_back(block->manifold->PlusJacobian(block->value));
    }
  }
  std::vector<std::vector<double>> scratch(max_blocks_per_term_,
                                           std::vector<double>(max_jacobian_size_));
  std::vector<const double*> values(max_blocks_per_term_);
  std::vector<double*> jacobian_pointers(max_blocks_per_term_);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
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
        const Eigen::MatrixXd& P = plus_jacobians[term.free_index[k]];
        const Eigen::Map<const RowMajor> ambient(scratch[k].data(), m,
                                                 term.blocks[k]->value.size());
        J->block(row, term.tangent_offsets[k], m, P.cols()).noalias() += ambient * P;
      }
    }
    row += m;
  }
}

double LeastSquaresProblem::Rms() const {
  Eigen::VectorXd r;
  Evaluate(&r, nullptr);
  return num_residuals_ > 0 ? std::sqrt(r.squaredNorm() / num_residuals_) : 0.0;
}

void LeastSquaresProblem::Plus(const Eigen::VectorXd& delta) {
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
  for (size_t f = 0; f < free_blocks_.size(); ++f) free_blocks_[f]->value = state[f];
}

}  // namespace pkmcal
