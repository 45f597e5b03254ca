#include "pkmcal/framework/least_squares_problem.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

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
  term.rows = dynamic_cast<const RowRangeEvaluation*>(term.constraint.get());
  if (term.rows &&
      (term.rows->NumRows() <= 0 || term.constraint->NumResiduals() % term.rows->NumRows() != 0)) {
    term.rows = nullptr;  // not a row stack after all: evaluated whole
  }
  ++cache_.point;
  num_residuals_ += term.constraint->NumResiduals();
  if (!terms_dirty_) IndexTerm(term);
  terms_.push_back(std::move(term));
}

void LeastSquaresProblem::SetFree(const std::string& block_name) {
  if (std::find(free_names_.begin(), free_names_.end(), block_name) != free_names_.end()) return;
  if (free_names_.empty()) {  // room for a sub-problem's blocks at once, not a regrowth each
    free_names_.reserve(8);
    free_blocks_.reserve(8);
  }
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
  free_euclidean_.clear();
  tangent_size_ = 0;
  for (const ParameterBlock* block : free_blocks_) {
    free_offsets_.push_back(tangent_size_);
    tangent_size_ += block->manifold->TangentSize();
    const Manifold* manifold = block->manifold.get();
    free_euclidean_.push_back(dynamic_cast<const EuclideanManifold*>(manifold) != nullptr ||
                              dynamic_cast<const AngleManifold*>(manifold) != nullptr);
  }
  terms_dirty_ = true;  // terms are re-indexed by the next evaluation
  tangent_names_valid_ = false;
  ++cache_.point;
}

void LeastSquaresProblem::RefreshIndex() const {
  if (!terms_dirty_) return;
  for (Term& term : terms_) IndexTerm(term);
  terms_dirty_ = false;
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
  term.local_offsets.assign(term.blocks.size(), -1);
  term.columns.clear();
  for (size_t k = 0; k < term.blocks.size(); ++k) {
    if (term.free_index[k] < 0) continue;
    term.local_offsets[k] = static_cast<int>(term.columns.size());
    const int t = term.blocks[k]->manifold->TangentSize();
    for (int c = 0; c < t; ++c) term.columns.push_back(term.tangent_offsets[k] + c);
  }
}

const std::vector<std::string>& LeastSquaresProblem::TangentNames() const {
  if (tangent_names_valid_) return tangent_names_;
  std::vector<std::string>& names = tangent_names_;
  names.clear();
  names.reserve(static_cast<size_t>(tangent_size_));
  for (const ParameterBlock* block : free_blocks_) {
    const int n = block->manifold->TangentSize();
    for (int k = 0; k < n; ++k) {
      if (n == 1) {
        names.push_back(block->name);
        continue;
      }
      // "limb1.n[2]", by hand: formed for every sub-problem's report.
      std::string name;
      name.reserve(block->name.size() + 4);
      name.append(block->name).append(1, '[').append(std::to_string(k + 1)).append(1, ']');
      names.push_back(std::move(name));
    }
  }
  tangent_names_valid_ = true;
  return names;
}

void LeastSquaresProblem::Evaluate(Eigen::VectorXd* residuals, Eigen::MatrixXd* J) const {
  if (J) {
    const EvaluationRef evaluation = EvaluateInPlace();
    *residuals = evaluation.residuals;
    *J = evaluation.jacobian;
    return;
  }
  if (cache_.residuals_at != cache_.point) {
    EvaluateUncached(&cache_.residuals, nullptr);
    cache_.residuals_at = cache_.point;
  }
  *residuals = cache_.residuals;
}

LeastSquaresProblem::EvaluationRef LeastSquaresProblem::EvaluateInPlace() const {
  if (cache_.jacobian_at != cache_.point) {
    EvaluateUncached(&cache_.residuals, &cache_.jacobian);
    cache_.residuals_at = cache_.jacobian_at = cache_.point;
  }
  return {cache_.residuals, cache_.jacobian};
}

LeastSquaresProblem::NormalRef LeastSquaresProblem::NormalEquationsInPlace() const {
  if (cache_.normal_at != cache_.point) {
    if (cache_.jacobian_at == cache_.point) {  // the Jacobian is there already: from it
      cache_.normal = NormalMatrix(cache_.jacobian);
      cache_.gradient.noalias() = cache_.jacobian.transpose() * cache_.residuals;
    } else {
      EvaluateNormal(&cache_.residuals, &cache_.normal, &cache_.gradient);
      cache_.residuals_at = cache_.point;
    }
    cache_.normal_at = cache_.point;
  }
  return {cache_.residuals, cache_.normal, cache_.gradient};
}

void LeastSquaresProblem::PreparePlusJacobians() const {
  // Per-block ambient-to-tangent maps, once per evaluation (none for a Euclidean block).
  std::vector<Eigen::MatrixXd>& plus_jacobians = workspace_.plus_jacobians;
  std::vector<char>& plus_is_identity = workspace_.plus_is_identity;
  plus_jacobians.resize(free_blocks_.size());
  plus_is_identity.resize(free_blocks_.size());
  for (size_t k = 0; k < free_blocks_.size(); ++k) {
    if (free_euclidean_[k]) {
      plus_is_identity[k] = 1;
      continue;
    }
    const ParameterBlock* block = free_blocks_[k];
    plus_jacobians[k] = block->manifold->PlusJacobian(block->value);
    const Eigen::MatrixXd& P = plus_jacobians[k];
    plus_is_identity[k] = P.rows() == P.cols() && P.isIdentity(0.0);
  }
}

namespace {

// Adds ambient (rows x a, row-major) * P (a x t) to the t columns `columns` (each `rows`
// long): the chain rule from a constraint's ambient Jacobian to the tangent one, by hand (the
// blocks are tiny; a general matrix product costs more than the sums).
inline void ChainRule(const double* ambient, int rows, int a, int t, bool identity,
                      const Eigen::MatrixXd& P, double* const* columns) {
  for (int c = 0; c < t; ++c) {
    double* column = columns[c];
    if (identity) {
      for (int i = 0; i < rows; ++i) column[i] += ambient[i * a + c];
      continue;
    }
    const double* p = P.col(c).data();
    for (int i = 0; i < rows; ++i) {
      const double* a_row = ambient + i * a;
      double sum = 0.0;
      for (int j = 0; j < a; ++j) sum += a_row[j] * p[j];
      column[i] += sum;
    }
  }
}

// One free block of a term, as the row kernels below read it: its ambient Jacobian rows
// (a values each, row-major), its map P to the tangent (a x t, column-major; none when the
// identity) and its first column among the term's.
enum class BlockShape { kGeneral, kCopy1, kCopy2, kCopy3, kMap32, kMap31 };
struct BlockRows {
  const double* ambient;
  const double* P;  // null: the identity
  int a, t, offset;
  BlockShape shape;
};

BlockShape ShapeOf(int a, int t, bool identity) {
  if (identity && a == t && a >= 1 && a <= 3) {
    return a == 1 ? BlockShape::kCopy1 : a == 2 ? BlockShape::kCopy2 : BlockShape::kCopy3;
  }
  if (!identity && a == 3 && t == 2) return BlockShape::kMap32;
  if (!identity && a == 3 && t == 1) return BlockShape::kMap31;
  return BlockShape::kGeneral;
}

// out = ambient (1 x A) * P (A x T, column-major), summed in the general loop's order; a copy
// for the identity.
template <int A, int T, bool kIdentity>
inline void ChainBlock(const double* ambient, const double* P, double* out) {
  if constexpr (kIdentity) {
    for (int c = 0; c < T; ++c) out[c] = ambient[c];
  } else {
    for (int c = 0; c < T; ++c) {
      double sum = 0.0;
      for (int j = 0; j < A; ++j) sum += ambient[j] * P[c * A + j];
      out[c] = sum;
    }
  }
}

// One row of one block into the term's tangent row: the shapes of nearly every block (a
// scalar, a point, a unit vector, a direction in a plane) with sizes known to the compiler,
// any other by the general loops (the same sums in the same order). A shape wider than the
// term (N) never occurs and is not instantiated (GCC's -Warray-bounds would flag it).
template <int N>
inline void ChainRow(const BlockRows& b, const double* ambient, double* out) {
  if (b.shape == BlockShape::kCopy1) return ChainBlock<1, 1, true>(ambient, b.P, out);
  if (b.shape == BlockShape::kMap31) return ChainBlock<3, 1, false>(ambient, b.P, out);
  if constexpr (N >= 2) {
    if (b.shape == BlockShape::kCopy2) return ChainBlock<2, 2, true>(ambient, b.P, out);
    if (b.shape == BlockShape::kMap32) return ChainBlock<3, 2, false>(ambient, b.P, out);
  }
  if constexpr (N >= 3) {
    if (b.shape == BlockShape::kCopy3) return ChainBlock<3, 3, true>(ambient, b.P, out);
  }
  if (!b.P) {
    for (int c = 0; c < b.t; ++c) out[c] = ambient[c];
    return;
  }
  for (int c = 0; c < b.t; ++c) {
    const double* p = b.P + static_cast<size_t>(c) * b.a;
    double sum = 0.0;
    for (int j = 0; j < b.a; ++j) sum += ambient[j] * p[j];
    out[c] = sum;
  }
}

// One block's tangent Jacobian rows for `count` rows into `rows` (N values a row, the block's
// columns at its offset): the shape's loop chosen once per block, not once per row.
template <int N, int A, int T, bool kIdentity>
inline void ChainBlockRows(const BlockRows& b, int first, int count, double* rows) {
  const double* ambient = b.ambient + static_cast<size_t>(first) * A;
  double* out = rows + b.offset;
  for (int i = 0; i < count; ++i) {
    ChainBlock<A, T, kIdentity>(ambient + static_cast<size_t>(i) * A, b.P, out + i * N);
  }
}
template <int N>
inline void ChainRows(const BlockRows& b, int first, int count, double* rows) {
  switch (b.shape) {
    case BlockShape::kCopy1:
      return ChainBlockRows<N, 1, 1, true>(b, first, count, rows);
    case BlockShape::kMap31:
      return ChainBlockRows<N, 3, 1, false>(b, first, count, rows);
    case BlockShape::kCopy2:
      if constexpr (N >= 2) return ChainBlockRows<N, 2, 2, true>(b, first, count, rows);
      break;
    case BlockShape::kMap32:
      if constexpr (N >= 2) return ChainBlockRows<N, 3, 2, false>(b, first, count, rows);
      break;
    case BlockShape::kCopy3:
      if constexpr (N >= 3) return ChainBlockRows<N, 3, 3, true>(b, first, count, rows);
      break;
    case BlockShape::kGeneral:
      break;
  }
  for (int i = 0; i < count; ++i) {
    ChainRow<N>(b, b.ambient + static_cast<size_t>(first + i) * b.a, rows + i * N + b.offset);
  }
}

// Rows per chunk of the kernels below: their tangent Jacobian rows sit on the stack.
constexpr int kKernelChunk = 64;

// Adds the normal equations of `count` rows to `normal` (the lower triangle of an N x N
// column-major matrix over the term's columns) and `gradient`: each row's tangent Jacobian
// row by the chain rule (block by block over a chunk of rows), then its rank-one update, row
// after row. N known at compile time: the updates unroll into straight-line code, as a
// hand-written solver's would.
template <int N>
void AccumulateRows(const BlockRows* blocks, int num_blocks, int count, const double* residuals,
                    double* normal, double* gradient) {
  // Local sums (no aliasing with the Jacobian rows: they stay in registers or the stack).
  double lower[N * (N + 1) / 2] = {};
  double g[N] = {};
  double rows[kKernelChunk * N];
  for (int first = 0; first < count; first += kKernelChunk) {
    const int chunk = std::min(kKernelChunk, count - first);
    for (int k = 0; k < num_blocks; ++k) ChainRows<N>(blocks[k], first, chunk, rows);
    for (int i = 0; i < chunk; ++i) {
      // A local copy: the compiler keeps the row (and the sums) in registers, as it does
      // not for a pointer into the chunk (measured: a third more instructions per row).
      double row[N];
      for (int c = 0; c < N; ++c) row[c] = rows[i * N + c];
      const double r = residuals[first + i];
      int e = 0;
      for (int c = 0; c < N; ++c) {
        g[c] += row[c] * r;
        for (int b = c; b < N; ++b) lower[e++] += row[b] * row[c];
      }
    }
  }
  int e = 0;
  for (int c = 0; c < N; ++c) {
    gradient[c] += g[c];
    for (int b = c; b < N; ++b) normal[c * N + b] += lower[e++];
  }
}

using RowKernel = void (*)(const BlockRows*, int, int, const double*, double*, double*);
template <int... N>
constexpr std::array<RowKernel, sizeof...(N)> MakeKernels(std::integer_sequence<int, N...>) {
  return {&AccumulateRows<N + 1>...};
}
// Kernels for terms of 1 to kMaxKernelColumns columns; wider terms take the general path.
constexpr int kMaxKernelColumns = 16;
constexpr std::array<RowKernel, kMaxKernelColumns> kRowKernels =
    MakeKernels(std::make_integer_sequence<int, kMaxKernelColumns>{});

}  // namespace

void LeastSquaresProblem::EvaluateUncached(Eigen::VectorXd* residuals, Eigen::MatrixXd* J) const {
  RefreshIndex();
  residuals->resize(num_residuals_);
  if (J) J->setZero(num_residuals_, tangent_size_);
  if (J) PreparePlusJacobians();
  std::vector<std::vector<double>>& scratch = workspace_.scratch;
  scratch.resize(max_blocks_per_term_);
  for (std::vector<double>& buffer : scratch) {
    if (buffer.size() < static_cast<size_t>(max_jacobian_size_)) buffer.resize(max_jacobian_size_);
  }
  std::vector<const double*>& values = workspace_.values;
  std::vector<double*>& jacobian_pointers = workspace_.jacobians;
  values.resize(max_blocks_per_term_);
  jacobian_pointers.resize(max_blocks_per_term_);
  std::vector<double*> columns;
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
        const int f = term.free_index[k];
        if (f < 0) continue;
        const ParameterBlock* block = term.blocks[k];
        const int a = static_cast<int>(block->value.size()), t = block->manifold->TangentSize();
        columns.resize(static_cast<size_t>(t));
        for (int c = 0; c < t; ++c) columns[c] = J->col(term.tangent_offsets[k] + c).data() + row;
        ChainRule(scratch[k].data(), m, a, t, workspace_.plus_is_identity[f] != 0,
                  workspace_.plus_jacobians[f], columns.data());
      }
    }
    row += m;
  }
}

void LeastSquaresProblem::EvaluateNormal(Eigen::VectorXd* residuals, Eigen::MatrixXd* normal,
                                         Eigen::VectorXd* gradient) const {
  RefreshIndex();
  residuals->resize(num_residuals_);
  normal->setZero(tangent_size_, tangent_size_);
  gradient->setZero(tangent_size_);
  PreparePlusJacobians();
  Workspace& w = workspace_;
  w.scratch.resize(max_blocks_per_term_);
  w.values.resize(max_blocks_per_term_);
  w.jacobians.resize(max_blocks_per_term_);
  double* column_pointers[64];
  std::vector<double*> many_columns;
  int row = 0;
  for (const Term& term : terms_) {
    const int m = term.constraint->NumResiduals();
    const int n = static_cast<int>(term.columns.size());
    for (size_t k = 0; k < term.blocks.size(); ++k) w.values[k] = term.blocks[k]->value.data();
    if (n == 0) {  // nothing free: residuals only
      std::fill(w.jacobians.begin(), w.jacobians.end(), nullptr);
      term.constraint->Evaluate(w.values.data(), residuals->data() + row, w.jacobians.data());
      row += m;
      continue;
    }
    // Rows in blocks of about kNormalRowBlock residuals where the constraint evaluates row
    // ranges; otherwise the whole term at once.
    const int rows = term.rows ? term.rows->NumRows() : 1;
    const int per_row = m / rows;
    const int rows_per_block = term.rows ? std::max(1, kNormalRowBlock / per_row) : 1;
    const int block_residuals = term.rows ? std::min(rows, rows_per_block) * per_row : m;
    for (size_t k = 0; k < term.blocks.size(); ++k) {
      if (term.free_index[k] < 0) {
        w.jacobians[k] = nullptr;
        continue;
      }
      const size_t size = static_cast<size_t>(block_residuals) * term.blocks[k]->value.size();
      if (w.scratch[k].size() < size) w.scratch[k].resize(size);
      w.jacobians[k] = w.scratch[k].data();
    }
    if (n > kMaxKernelColumns && w.block_rows.size() < static_cast<size_t>(block_residuals) * n) {
      w.block_rows.resize(static_cast<size_t>(block_residuals) * n);
    }
    w.term_normal.setZero(n, n);
    w.term_gradient.setZero(n);
    double** columns = column_pointers;
    if (n > 64) {
      many_columns.resize(static_cast<size_t>(n));
      columns = many_columns.data();
    }
    for (int begin = 0; begin < rows; begin += rows_per_block) {
      const int end = std::min(rows, begin + rows_per_block);
      const int count = term.rows ? (end - begin) * per_row : m;
      double* r = residuals->data() + row;
      if (term.rows) {
        term.rows->EvaluateRows(begin, end, w.values.data(), r, w.jacobians.data());
      } else {
        term.constraint->Evaluate(w.values.data(), r, w.jacobians.data());
      }
      if (n <= kMaxKernelColumns) {
        BlockRows blocks[kMaxKernelColumns];
        int num_blocks = 0;
        for (size_t k = 0; k < term.blocks.size(); ++k) {
          const int f = term.free_index[k];
          if (f < 0) continue;
          const ParameterBlock* block = term.blocks[k];
          const bool identity = w.plus_is_identity[f] != 0;
          const int a = static_cast<int>(block->value.size());
          const int t = block->manifold->TangentSize();
          blocks[num_blocks++] = {w.scratch[k].data(),
                                  identity ? nullptr : w.plus_jacobians[f].data(),
                                  a,
                                  t,
                                  term.local_offsets[k],
                                  ShapeOf(a, t, identity)};
        }
        kRowKernels[n - 1](blocks, num_blocks, count, r, w.term_normal.data(),
                           w.term_gradient.data());
        row += count;
        continue;
      }
      // Wider terms: this block's tangent Jacobian, column by column (count x n,
      // column-major), then column dot products.
      std::fill(w.block_rows.begin(), w.block_rows.begin() + static_cast<size_t>(count) * n, 0.0);
      for (int c = 0; c < n; ++c) columns[c] = w.block_rows.data() + static_cast<size_t>(c) * count;
      for (size_t k = 0; k < term.blocks.size(); ++k) {
        const int f = term.free_index[k];
        if (f < 0) continue;
        const ParameterBlock* block = term.blocks[k];
        const int a = static_cast<int>(block->value.size()), t = block->manifold->TangentSize();
        ChainRule(w.scratch[k].data(), count, a, t, w.plus_is_identity[f] != 0, w.plus_jacobians[f],
                  columns + term.local_offsets[k]);
      }
      const Eigen::Map<const Eigen::MatrixXd> B(w.block_rows.data(), count, n);
      const Eigen::Map<const Eigen::VectorXd> rb(r, count);
      for (int a = 0; a < n; ++a) {
        w.term_gradient[a] += B.col(a).dot(rb);
        for (int b = a; b < n; ++b) w.term_normal(b, a) += B.col(b).dot(B.col(a));
      }
      row += count;
    }
    for (int a = 0; a < n; ++a) {
      (*gradient)[term.columns[a]] += w.term_gradient[a];
      for (int b = 0; b < n; ++b) {
        (*normal)(term.columns[b], term.columns[a]) +=
            b >= a ? w.term_normal(b, a) : w.term_normal(a, b);
      }
    }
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
  ++cache_.point;
  for (size_t f = 0; f < free_blocks_.size(); ++f) {
    ParameterBlock& block = *free_blocks_[f];
    const int n = block.manifold->TangentSize();
    if (dynamic_cast<const EuclideanManifold*>(block.manifold.get())) {
      block.value += delta.segment(free_offsets_[f], n);  // Plus, in place
    } else {
      block.value = block.manifold->Plus(block.value, delta.segment(free_offsets_[f], n));
    }
    if (block.lower) block.value = block.value.cwiseMax(*block.lower);
    if (block.upper) block.value = block.value.cwiseMin(*block.upper);
  }
}

std::vector<Eigen::VectorXd> LeastSquaresProblem::SaveState() const {
  std::vector<Eigen::VectorXd> state;
  for (const ParameterBlock* block : free_blocks_) state.push_back(block->value);
  return state;
}

void LeastSquaresProblem::SaveState(std::vector<Eigen::VectorXd>* state) const {
  state->resize(free_blocks_.size());
  for (size_t f = 0; f < free_blocks_.size(); ++f) (*state)[f] = free_blocks_[f]->value;
}

void LeastSquaresProblem::RestoreState(const std::vector<Eigen::VectorXd>& state) {
  ++cache_.point;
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
