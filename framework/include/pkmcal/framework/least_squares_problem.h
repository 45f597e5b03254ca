#pragma once
// A nonlinear least-squares problem over named parameter blocks: minimise 1/2 sum |r_k|^2,
// where each term r_k is a Constraint over some blocks. Only blocks marked free move; the
// problem works in the tangent space of the free blocks' manifolds, so every optimizer (the
// seed's Gauss-Newton, Levenberg-Marquardt, NLopt) sees a plain vector space around the
// current point.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/constraint.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/robust_loss.h"

namespace pkmcal {

class LeastSquaresProblem {
 public:
  /// The problem reads and moves the blocks of `store`, which must outlive it.
  explicit LeastSquaresProblem(ParameterStore* store) : store_(store) {}

  /// Adds a term; throws Error naming the constraint and block if a block is missing or
  /// its size differs from what the constraint reads.
  void AddTerm(std::shared_ptr<const Constraint> constraint,
               const std::vector<std::string>& block_names);
  /// The same with blocks of the store already looked up (ParameterStore::Get).
  void AddTermOnBlocks(std::shared_ptr<const Constraint> constraint,
                       const std::vector<ParameterBlock*>& blocks);
  /// Frees a block (all are fixed until freed); throws Error if it is not in the store.
  void SetFree(const std::string& block_name);
  /// Fixes a free block again (no effect on a fixed one).
  void SetFixed(const std::string& block_name);

  int NumResiduals() const { return num_residuals_; }
  int NumTerms() const { return static_cast<int>(terms_.size()); }
  /// Total tangent size of the free blocks: the number of identified parameters.
  int TangentSize() const { return tangent_size_; }
  const std::vector<std::string>& FreeBlocks() const { return free_names_; }
  /// "limb1.n[2]": one name per tangent coordinate (formed once per set of free blocks).
  const std::vector<std::string>& TangentNames() const;

  /// Where residual `index` (0-based, < NumResiduals) comes from: its term, in the order
  /// the terms were added, and its index among that term's residuals.
  struct ResidualOrigin {
    int term = 0;
    int index_in_term = 0;
    int term_residuals = 0;  ///< the term's NumResiduals
    std::string constraint;  ///< the term's constraint's Name()
  };
  ResidualOrigin OriginOf(int index) const;

  /// Residuals at the current point and, if J is not null, their Jacobian with respect to
  /// the tangent coordinates of the free blocks (NumResiduals x TangentSize). The last
  /// evaluation is remembered: asking again at the same point (no Plus or RestoreState since,
  /// no block changed through the store) costs a copy.
  void Evaluate(Eigen::VectorXd* residuals, Eigen::MatrixXd* J) const;
  /// The same evaluation, residuals and Jacobian, without the copies: references to the
  /// problem's own storage, which every later EvaluateInPlace refreshes in place (the same
  /// references then hold the new point's values) and Evaluate, Plus or RestoreState may
  /// leave stale.
  struct EvaluationRef {
    const Eigen::VectorXd& residuals;
    const Eigen::MatrixXd& jacobian;
  };
  EvaluationRef EvaluateInPlace() const;
  /// The normal equations at the current point without the Jacobian: the residuals, J^T J
  /// (TangentSize square) and J^T r, accumulated term by term and row block by row block
  /// (each term's rows in blocks of kNormalRowBlock), so that J is never stored. Formed once
  /// per point; from the stored Jacobian when EvaluateInPlace already made it at this point.
  /// References to the problem's own storage, as EvaluateInPlace's.
  struct NormalRef {
    const Eigen::VectorXd& residuals;
    const Eigen::MatrixXd& normal;
    const Eigen::VectorXd& gradient;
  };
  NormalRef NormalEquationsInPlace() const;
  /// NormalEquationsInPlace().normal: J^T J at the current point (the identification check
  /// before a solve and its first step share it).
  const Eigen::MatrixXd& NormalMatrixInPlace() const { return NormalEquationsInPlace().normal; }
  /// Forget the remembered evaluation (call after changing block values behind the problem's
  /// back, through the store).
  void Invalidate() const { ++cache_.point; }
  double Rms() const;

  /// Moves every free block by its part of `delta` (TangentSize).
  void Plus(const Eigen::VectorXd& delta);

  /// The free blocks' values, to restore after a rejected step.
  std::vector<Eigen::VectorXd> SaveState() const;
  /// The same into `state`, reusing its storage (an optimizer saves the point at every step).
  void SaveState(std::vector<Eigen::VectorXd>* state) const;
  void RestoreState(const std::vector<Eigen::VectorXd>& state);

  ParameterStore& store() const { return *store_; }

  // Robust losses over rows (robust_loss.h). A term whose residual count is a multiple of
  // `rows` stacks its residuals row by row (PlanRunOptions::data); a row's residual block is
  // all such residuals of that row, over every such term of the problem. With a loss the cost
  // is 1/2 sum_rows rho(|r_row|^2) + 1/2 |r_other|^2 (the residuals of terms that do not stack
  // over the rows, e.g. priors, stay plain squares); without one, 1/2 |r|^2.

  /// Sets the loss (nullptr: plain squares) and the row count; rows >= 1 with a loss.
  void SetRowLoss(std::shared_ptr<const RobustLoss> loss, int rows);
  const RobustLoss* loss() const { return loss_.get(); }
  /// The row of each residual (0-based), -1 for a residual of a term that does not stack over
  /// `rows` rows.
  std::vector<int> ResidualRows(int rows) const;
  /// |r_row|^2 for each of `rows` rows, from residuals `r` of this problem.
  Eigen::VectorXd RowSquaredNorms(const Eigen::VectorXd& r, int rows) const;
  /// The cost at residuals `r`: exactly 0.5 * r.squaredNorm() without a loss.
  double Cost(const Eigen::VectorXd& r) const;
  /// Each residual's IRLS weight rho'(|r_row|^2) at residuals `r` (1 outside the rows).
  Eigen::VectorXd ResidualWeights(const Eigen::VectorXd& r) const;
  /// Each row's weight rho'(|r_row|^2) at residuals `r` (empty without a loss).
  Eigen::VectorXd RowWeights(const Eigen::VectorXd& r) const;

 private:
  struct Term {
    std::shared_ptr<const Constraint> constraint;
    const RowRangeEvaluation* rows = nullptr;  // the constraint's, if it evaluates row ranges
    std::vector<ParameterBlock*> blocks;
    std::vector<int> tangent_offsets;  // -1 for a fixed block
    std::vector<int> free_index;       // index into free_blocks_, -1 for a fixed block
    std::vector<int> local_offsets;    // offset of each free block among the term's columns
    std::vector<int> columns;          // the tangent coordinate of each of the term's columns
  };
  void Reindex();
  void IndexTerm(Term& term) const;
  // Buffers reused across evaluations (not thread-safe: one problem, one thread).
  struct Workspace {
    std::vector<std::vector<double>> scratch;
    std::vector<const double*> values;
    std::vector<double*> jacobians;
    std::vector<Eigen::MatrixXd> plus_jacobians;  ///< per free block, this evaluation's
    std::vector<char> plus_is_identity;           ///< per free block: Euclidean, no chain rule
    std::vector<double> block_rows;  ///< a row block of a term's tangent Jacobian, column-major
    Eigen::MatrixXd term_normal;     ///< a term's J^T J over its own columns (lower triangle)
    Eigen::VectorXd term_gradient;
  };
  mutable Workspace workspace_;
  struct Cache {
    // `point` counts the moves of the point (Plus, RestoreState, Invalidate, a new term or
    // free block); each stored result remembers the point it belongs to.
    std::uint64_t point = 1, residuals_at = 0, jacobian_at = 0, normal_at = 0;
    Eigen::VectorXd residuals;
    Eigen::MatrixXd jacobian;
    Eigen::MatrixXd normal;
    Eigen::VectorXd gradient;
  };
  mutable Cache cache_;
  void RefreshIndex() const;
  void PreparePlusJacobians() const;
  void EvaluateUncached(Eigen::VectorXd* residuals, Eigen::MatrixXd* J) const;
  void EvaluateNormal(Eigen::VectorXd* residuals, Eigen::MatrixXd* normal,
                      Eigen::VectorXd* gradient) const;

  ParameterStore* store_;
  mutable std::vector<Term> terms_;  // their indices into the free blocks are refreshed lazily
  mutable bool terms_dirty_ = false;
  std::vector<std::string> free_names_;
  std::vector<ParameterBlock*> free_blocks_;
  std::vector<int> free_offsets_;
  std::vector<char> free_euclidean_;  // per free block: PlusJacobian is the identity
  mutable std::vector<std::string> tangent_names_;
  mutable bool tangent_names_valid_ = false;
  int num_residuals_ = 0;
  int tangent_size_ = 0;
  std::shared_ptr<const RobustLoss> loss_;
  int loss_rows_ = 0;
  mutable int max_blocks_per_term_ = 0;
  mutable int max_jacobian_size_ = 0;
};

/// Rows per block when LeastSquaresProblem accumulates the normal equations.
inline constexpr int kNormalRowBlock = 64;

/// The normal matrix J^T J of a tall, narrow Jacobian (many residuals, few parameters: the
/// shape of every limb-wise calibration problem), as column dot products: for these shapes
/// cheaper than a general or rank-update product, which packs the whole matrix first.
Eigen::MatrixXd NormalMatrix(const Eigen::MatrixXd& J);

/// The problem's merit as an RMS (m): sqrt(2 Cost(r) / residuals), exactly the RMS of `r`
/// without a loss. Optimizers take their decisions (line search, stopping rule) on it.
double MeritRms(const LeastSquaresProblem& problem, const Eigen::VectorXd& r);

}  // namespace pkmcal
