#pragma once
// What a user knows about parameter blocks before calibrating: blocks to keep at their start
// (`--fix`) and priors around the start (`--prior NAME=SIGMA`, "the rods are 217 mm +- 1 mm").
// Names are the blocks' names as the report prints them (`limb1.n`, `leg3.L`, a sub-problem's
// own blocks such as `limb2.r_Q`), with `*` matching any run of characters. RunPlan applies
// them to every sub-problem of every stage, whatever the mechanism (docs/fit-verdict.md).

#include <Eigen/Core>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "pkmcal/framework/constraint.h"
#include "pkmcal/framework/least_squares_problem.h"
#include "pkmcal/framework/manifold.h"
#include "pkmcal/framework/optimizer.h"

namespace pkmcal {

/// Whether `name` matches `pattern` as a whole, `*` matching any (possibly empty) run of
/// characters and every other character itself.
bool MatchesBlockPattern(std::string_view pattern, std::string_view name);

struct BlockPriorSpec {
  std::string pattern;
  double sigma = 0.0;  ///< m or rad, in the block's tangent coordinates; finite, > 0
};

struct BlockChoices {
  std::vector<std::string> fixed;      ///< patterns of blocks kept at their start
  std::vector<BlockPriorSpec> priors;  ///< the first matching prior applies to a block
  /// The residual noise scale (m) that weighs priors against the data. 0: each sub-problem
  /// estimates its own (SolveWithPriors).
  double residual_scale = 0.0;
  bool empty() const { return fixed.empty() && priors.empty(); }
};

/// A prior as a residual: (scale / sigma) * Minus(x, centre) in the block's tangent
/// coordinates, with the Jacobian PlusJacobian(x)^+ so that the tangent Jacobian is
/// (scale / sigma) I (exact at the centre, and for Euclidean blocks everywhere). `scale` is
/// shared so the weight can follow the sub-problem's residual scale.
class BlockPrior final : public Constraint {
 public:
  BlockPrior(std::string block, Eigen::VectorXd centre, double sigma,
             std::shared_ptr<const Manifold> manifold, std::shared_ptr<const double> scale);
  std::string Name() const override { return "BlockPrior(" + block_ + ")"; }
  int NumResiduals() const override { return manifold_->TangentSize(); }
  std::vector<int> BlockSizes() const override { return {manifold_->AmbientSize()}; }
  std::vector<std::string> BlockRoles() const override { return {block_}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override;

  const std::string& block() const { return block_; }
  const Eigen::VectorXd& centre() const { return centre_; }
  double sigma() const { return sigma_; }
  /// Minus(value, centre): how far the block is from the prior's centre.
  Eigen::VectorXd Deviation(const Eigen::VectorXd& value) const;

 private:
  std::string block_;
  Eigen::VectorXd centre_;
  double sigma_;
  std::shared_ptr<const Manifold> manifold_;
  std::shared_ptr<const double> scale_;
};

/// A prior's outcome in one sub-problem: the estimate's deviation from the centre, and `pull`,
/// its largest component in units of the spread it would have if the prior were right:
/// sqrt(sigma^2 - sd^2), sd the posterior standard deviation (for a linear problem exactly
/// (x_data - centre) / sqrt(sigma^2 + var_data), the data-only estimate against the prior).
/// A pull above kPriorTension means the data pull hard against the prior.
struct PriorOutcome {
  std::string block;
  double sigma = 0.0;
  std::vector<double> deviation;
  double pull = 0.0;
};
inline constexpr double kPriorTension = 3.0;

/// The fixes and priors applied to one sub-problem.
struct AppliedChoices {
  std::vector<std::string> fixed;  ///< blocks the sub-problem would have freed, now fixed
  std::vector<std::shared_ptr<const BlockPrior>> priors;
  std::shared_ptr<double> scale = std::make_shared<double>(1.0);
  int data_residuals = 0;  ///< the residuals before the prior terms (these come last)
};

/// Fixes the free blocks of `problem` that match a fixed pattern (a block the plan's initial
/// values hold is put back to its initial value, others keep the builder's start) and adds a
/// prior term for each other free block that matches a prior. Records in `matched` the
/// patterns that matched a block of the store.
AppliedChoices ApplyBlockChoices(const BlockChoices& choices, const ParameterStore& initial,
                                 LeastSquaresProblem& problem, std::set<std::string>* matched);

/// Solves a problem that has prior terms. The priors' weight is scale / sigma, the scale being
/// choices.residual_scale when set; otherwise the residual scale s = sqrt(|r_data|^2 / (m - n))
/// of the data alone where they determine the problem (a fit without the priors first), and
/// where they do not, s iterated with the solution (up to 30 passes from the previous one,
/// until s changes by less than 1e-6). Iterations and evaluations are summed and the RMS
/// history runs on through the passes.
SolverSummary SolveWithPriors(const Optimizer& optimizer, LeastSquaresProblem& problem,
                              const SolverOptions& options, const BlockChoices& choices,
                              const AppliedChoices& applied);

/// Puts every block of `parameters` that matches a fixed pattern back to its value in
/// `initial` (a stage's write-back may have moved it through another block, e.g. a
/// reparametrisation of it).
void RestoreFixed(const BlockChoices& choices, const ParameterStore& initial,
                  ParameterStore& parameters);

/// The blocks of `consumed` that are in `estimated` (an earlier stage produced them), not free
/// in `problem` and not fixed by `choices`: estimates the sub-problem's residuals rest on. For
/// a sub-problem of limb `limb` (> 0), chain blocks of other chains ("limb2.n" for limb 1,
/// plan_building.h's names) are taken as not read.
std::vector<std::string> InheritedBlocks(const std::vector<std::string>& consumed,
                                         const std::set<std::string>& estimated,
                                         const LeastSquaresProblem& problem,
                                         const BlockChoices& choices, int limb);

/// Throws Error, naming the option, for the first pattern that is neither in `matched` nor
/// matches one of `names`.
void CheckChoicesMatched(const BlockChoices& choices, const std::vector<std::string>& names,
                         const std::set<std::string>& matched);

/// Each applied prior's outcome at the problem's current point, with the posterior standard
/// deviations by block (SubProblemReport::std_dev_by_block).
std::vector<PriorOutcome> PriorOutcomes(
    const LeastSquaresProblem& problem, const AppliedChoices& applied,
    const std::vector<std::pair<std::string, std::vector<double>>>& std_dev_by_block);

}  // namespace pkmcal
