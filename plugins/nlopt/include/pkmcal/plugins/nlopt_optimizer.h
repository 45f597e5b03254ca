#pragma once
// Any local NLopt algorithm as a pkmcal Optimizer, chosen by its NLopt name (after Drake's
// nlopt_solver.cc): "nlopt:LD_SLSQP", "nlopt:LN_BOBYQA", ... Gradient-based algorithms (LD_*)
// get the analytic gradient J^T r; derivative-free ones (LN_*) get only the cost.
//
// The cost is f(delta) = 1/2 |r(Plus(base, delta))|^2 (m^2) over the tangent coordinates delta
// of the free blocks (m, rad) around a base point. Blocks on curved manifolds (unit vectors,
// rotations) stay on them, and the gradient is exact with respect to delta: the problem's
// Jacobian is tangent at the evaluated point x = Plus(base, delta), in x's own tangent basis,
// so it is carried back to the chart at base by the chain rule through Minus(., x), the
// derivative d Minus(Plus(base, delta + h), x) / dh taken by central differences of the
// manifold maps (no residual evaluations; Euclidean blocks skip it). That matrix is
// invertible, so the gradient vanishes exactly where J^T r does.
//
// Robust losses: with a loss on the problem (LeastSquaresProblem::SetRowLoss) the cost is the
// robustified one, LeastSquaresProblem::Cost (1/2 sum of rho(|r_row|^2)), and the gradient its
// exact one, J^T W r with W the rows' weights rho'; rms_history stays the plain RMS.
//
// Re-centring: NLopt runs in rounds. Each round starts at delta = 0 around the best point so
// far, with at most 200 (n + 1) evaluations (n = TangentSize) and NLopt's xtol_abs =
// step_tolerance, ftol_rel = relative_rms_tolerance, initial step 1e-4 (m or rad) per
// coordinate; after it, the base moves to the best point found. One round is one update of
// the base: rounds repeat until the contract's stopping rule holds for a round's net update
// (largest component below SolverOptions::step_tolerance, or relative RMS change below
// relative_rms_tolerance), at most max_iterations rounds. Small charts keep the manifold's
// distortion negligible, and derivative-free methods restart with fresh models.
//
// Scaling: for LD_* algorithms NLopt sees s f with s chosen at each round's base so that the
// gradient there has max-norm 1e-3. Calibration costs are ~1e-8 m^2, and LD_LBFGS and
// LD_TNEWTON stop on an absolute gradient test (max-norm 1e-8) that the bare gradient would
// meet far from the minimiser; the scale also makes a quasi-Newton method's first step about
// one calibration correction. It costs one evaluation with J per round.
//
// Summary: `iterations` counts the objective evaluations that improved on the best cost so
// far (NLopt has no common notion of an iteration); `evaluations` counts every residual
// evaluation, those at the start and at each LD_* round's base included; `rms_history` is
// the RMS at the start, then after each improvement.
//
// Termination: kConverged when a round meets the stopping rule, whatever code NLopt returned
// (a round that cannot move the point is converged; a success code alone is not: re-centring
// often shows NLopt stopped early, e.g. LN_COBYLA shrinking its trust region in a narrow
// valley). Out of rounds: kMaxIterations after a success or MAXEVAL/MAXTIME code, kFailure
// after any other ("nlopt: NLOPT_ROUNDOFF_LIMITED (-4)"); both messages name NLopt's last
// code. A non-finite residual or gradient, an exception from a constraint, or NLopt refusing
// its settings stops the run with kFailure. The problem is always left at the best point.
//
// Runs are deterministic: NLopt's random seed is fixed before every run (nlopt_srand is
// process-global, so concurrent Solves of randomised algorithms, e.g. LN_PRAXIS, race on it).
// Box bounds of Euclidean blocks are passed to NLopt (LN_NEWUOA ignores them; Plus clamps).

#include <string>
#include <vector>

#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/optimizer_registry.h"

namespace pkmcal {

class NloptOptimizer final : public Optimizer {
 public:
  /// `algorithm` is NLopt's name without the "NLOPT_" prefix, e.g. "LD_SLSQP". Throws
  /// UsageError listing the valid names if it is unknown, global (GN_*, GD_*, G_MLSL*), the
  /// bare AUGLAG/AUGLAG_EQ (no subsidiary optimizer) or not compiled into this NLopt.
  /// The AUGLAG family LD/LN_AUGLAG(_EQ) runs with an explicit subsidiary optimizer
  /// (LD_LBFGS, resp. LN_BOBYQA) and xtol_abs set, which avoids NLopt 2.7.1's crash.
  explicit NloptOptimizer(const std::string& algorithm);

  /// "nlopt:" + the algorithm's name.
  std::string Name() const override;
  const std::string& Algorithm() const { return algorithm_; }
  /// Whether NLopt gets the gradient (LD_* algorithms).
  bool UsesGradient() const;
  SolverSummary Solve(LeastSquaresProblem& problem, const SolverOptions& options) const override;
  /// No: NLopt's random seed (set before every run, for determinism) is process-global.
  bool ThreadSafe() const override { return false; }

  /// Every algorithm name the constructor accepts, in NLopt's order.
  static std::vector<std::string> LocalAlgorithms();

 private:
  std::string algorithm_;
  int algorithm_id_;  // an nlopt_algorithm; int keeps nlopt.h out of this header
};

/// Registers the "nlopt:" family: nlopt:ALGORITHM for any local NLopt algorithm, listing
/// nlopt:LD_SLSQP, LD_LBFGS, LD_MMA, LD_CCSAQ, LD_TNEWTON, LN_BOBYQA, LN_COBYLA,
/// LN_NELDERMEAD and LN_SBPLX as examples.
void RegisterNloptOptimizers(OptimizerRegistry& registry);

}  // namespace pkmcal
