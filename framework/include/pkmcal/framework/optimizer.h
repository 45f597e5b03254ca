#pragma once
// Optimizers behind one interface (after Drake's SolverInterface and Ceres' Solver::Summary):
// chosen by name at run time, they move a LeastSquaresProblem's free blocks and return a
// summary that is data.

#include <string>
#include <vector>

#include "pkmcal/framework/least_squares_problem.h"

namespace pkmcal {

/// The contract's stopping rule (interface.md, `calibrate --report`): stop when the largest
/// update component falls below `step_tolerance` (m or rad) or the relative change of the RMS
/// residual below `relative_rms_tolerance`.
struct SolverOptions {
  int max_iterations = 50;
  double step_tolerance = 1e-10;
  double relative_rms_tolerance = 1e-12;
};

enum class Termination {
  kConverged,      ///< the stopping rule held
  kMaxIterations,  ///< max_iterations updates without meeting it
  kFailure         ///< the optimizer failed (non-finite values, a backend error)
};

struct SolverSummary {
  std::string optimizer;
  Termination termination = Termination::kFailure;
  std::string message;  ///< "converged", or what failed (backend codes included)
  /// The backend's own words on a stop short of convergence, where it has any: "nlopt:
  /// NLOPT_MAXEVAL_REACHED (5) in the last of 50 rounds" (the bench's `status` carries it).
  std::string detail;
  int iterations = 0;               ///< parameter updates taken
  int evaluations = 0;              ///< evaluations of the residuals
  std::vector<double> rms_history;  ///< RMS residual (m) at the start, then after each update
  bool converged() const { return termination == Termination::kConverged; }
  double final_rms() const { return rms_history.empty() ? 0.0 : rms_history.back(); }
  /// "converged", "max-iterations" or "failed: ..." (the report's `termination`).
  std::string TerminationText() const;
};

class Optimizer {
 public:
  virtual ~Optimizer() = default;
  virtual std::string Name() const = 0;
  /// Whether this optimizer can solve `problem`; if not, `why` says why.
  virtual bool CanSolve(const LeastSquaresProblem& problem, std::string* why) const;
  /// Moves the problem's free blocks to the minimiser it finds. Never throws on numerical
  /// failure: the summary says what happened.
  virtual SolverSummary Solve(LeastSquaresProblem& problem, const SolverOptions& options) const = 0;
  /// Whether Solve may run on several problems at once from different threads.
  virtual bool ThreadSafe() const { return true; }
};

/// The seed's Gauss-Newton, Eqs. (11) and (15), on the parameters' manifolds: full steps
/// delta = -(J^T J)^-1 J^T r in the tangent space, then Plus.
class GaussNewtonOptimizer final : public Optimizer {
 public:
  std::string Name() const override { return "gauss-newton"; }
  SolverSummary Solve(LeastSquaresProblem& problem, const SolverOptions& options) const override;
};

/// Levenberg-Marquardt with Marquardt's diagonal scaling and Nielsen's damping update.
class LevenbergMarquardtOptimizer final : public Optimizer {
 public:
  std::string Name() const override { return "levenberg-marquardt"; }
  SolverSummary Solve(LeastSquaresProblem& problem, const SolverOptions& options) const override;
};

}  // namespace pkmcal
