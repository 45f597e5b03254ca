#include "pkmcal/framework/optimizer.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <cmath>

namespace pkmcal {

std::string SolverSummary::TerminationText() const {
  switch (termination) {
    case Termination::kConverged:
      return "converged";
    case Termination::kMaxIterations:
      return "max-iterations";
    case Termination::kFailure:
      return "failed: " + message;
  }
  return message;
}

bool Optimizer::CanSolve(const LeastSquaresProblem& problem, std::string* why) const {
  if (problem.TangentSize() == 0) {
    if (why) *why = "the problem has no free parameters";
    return false;
  }
  return true;
}

namespace {

// Halvings of a Gauss-Newton step that raises the cost before giving up: 2^-40 ~ 1e-12.
constexpr int kMaxStepHalvings = 40;
// A full step that raises the RMS by at most this fraction is taken as the seed takes it: at
// the noise floor the last steps move the RMS by rounding (up as often as down), which no
// shorter step improves. An overshoot from a far start raises it by far more.
constexpr double kTolerableRise = 1e-4;

double Rms(const Eigen::VectorXd& r) {
  return r.size() > 0 ? std::sqrt(r.squaredNorm() / r.size()) : 0.0;
}

// The contract's stopping rule, after an accepted update.
bool Converged(const Eigen::VectorXd& step, double rms_before, double rms_after,
               const SolverOptions& options) {
  if (step.lpNorm<Eigen::Infinity>() < options.step_tolerance) return true;
  const double scale = std::max(rms_before, 1e-300);
  return std::abs(rms_before - rms_after) / scale < options.relative_rms_tolerance;
}

// Solves the normal equations A x = b robustly: Cholesky (LDLT), or QR when it is not
// positive definite. `ldlt` is the caller's, reused from step to step (its storage, not its
// values: each call factorises A afresh).
void SolveNormal(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                 Eigen::LDLT<Eigen::MatrixXd>* ldlt, Eigen::VectorXd* x) {
  ldlt->compute(A);
  if (ldlt->info() == Eigen::Success && ldlt->isPositive()) {
    *x = ldlt->solve(b);
    if (x->allFinite()) return;
  }
  *x = A.colPivHouseholderQr().solve(b);
}

// The RMS the optimizer's decisions use: the plain RMS, or with a robust loss the merit RMS of
// the robust cost (MeritRms).
double Merit(const LeastSquaresProblem& problem, const Eigen::VectorXd& r) {
  return problem.loss() ? MeritRms(problem, r) : Rms(r);
}

// The normal equations of one iteratively reweighted least-squares step: J^T W J and J^T W r
// with W the rows' weights rho'(|r_row|^2) at the current point.
void WeightedNormal(const LeastSquaresProblem& problem, const Eigen::VectorXd& r,
                    const Eigen::MatrixXd& J, Eigen::MatrixXd* normal, Eigen::VectorXd* gradient) {
  const Eigen::VectorXd root = problem.ResidualWeights(r).cwiseSqrt();
  const Eigen::MatrixXd weighted = root.asDiagonal() * J;
  *normal = NormalMatrix(weighted);
  *gradient = weighted.transpose() * root.cwiseProduct(r);
}

}  // namespace

SolverSummary GaussNewtonOptimizer::Solve(LeastSquaresProblem& problem,
                                          const SolverOptions& options) const {
  SolverSummary summary;
  summary.optimizer = Name();
  std::string why;
  if (!CanSolve(problem, &why)) {
    summary.message = why;
    return summary;
  }
  // With a robust loss each step is one of iteratively reweighted least squares (the weights
  // at the current point, from the stored Jacobian), and the line search and stopping rule work
  // on the robust cost; rms_history stays the plain RMS of the residuals. Without one, every
  // evaluation accumulates the normal equations and no Jacobian is stored.
  const bool robust = problem.loss() != nullptr;
  // The problem's own residuals, by reference: each evaluation overwrites them.
  const Eigen::VectorXd& residuals =
      robust ? problem.EvaluateInPlace().residuals : problem.NormalEquationsInPlace().residuals;
  const auto evaluate = [&problem, robust] {
    if (robust) {
      problem.EvaluateInPlace();
    } else {
      problem.NormalEquationsInPlace();
    }
  };
  ++summary.evaluations;
  double rms = Merit(problem, residuals);
  summary.rms_history.push_back(Rms(residuals));
  summary.termination = Termination::kMaxIterations;
  summary.message = "max-iterations";
  Eigen::MatrixXd weighted_normal;
  Eigen::VectorXd weighted_gradient, step;
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
  std::vector<Eigen::VectorXd> saved;  // the point before a step (its storage reused)
  while (summary.iterations < options.max_iterations) {
    // Eqs. (11), (15): the full Gauss-Newton step, in the tangent space.
    if (robust) {
      const LeastSquaresProblem::EvaluationRef evaluation = problem.EvaluateInPlace();
      WeightedNormal(problem, evaluation.residuals, evaluation.jacobian, &weighted_normal,
                     &weighted_gradient);
      SolveNormal(weighted_normal, weighted_gradient, &ldlt, &step);
    } else {
      const LeastSquaresProblem::NormalRef equations = problem.NormalEquationsInPlace();
      SolveNormal(equations.normal, equations.gradient, &ldlt, &step);
    }
    step = -step;
    if (!step.allFinite()) {
      summary.termination = Termination::kFailure;
      summary.message = "non-finite Gauss-Newton step";
      return summary;
    }
    problem.SaveState(&saved);
    problem.Plus(step);
    ++summary.iterations;
    evaluate();  // refreshes `residuals`: the same storage, the new point
    ++summary.evaluations;
    double new_rms = Merit(problem, residuals);
    // The full step is taken as the seed takes it whenever it does not raise the cost (or
    // raises it by no more than kTolerableRise, or the stopping rule holds). Far from the solution
    // the linearisation can overshoot: then the step is halved until the cost falls (a backtracking
    // line search along the Gauss-Newton direction, which is a descent direction), and a shortened
    // step never ends the iteration as converged.
    double fraction = 1.0;
    int halvings = 0;
    while (!std::isfinite(new_rms) || (fraction == 1.0 ? new_rms > rms * (1.0 + kTolerableRise) &&
                                                             !Converged(step, rms, new_rms, options)
                                                       : new_rms >= rms)) {
      if (halvings == kMaxStepHalvings) {
        problem.RestoreState(saved);
        evaluate();
        ++summary.evaluations;
        summary.termination = Termination::kFailure;
        summary.message = std::isfinite(new_rms)
                              ? "no step along the Gauss-Newton direction reduces the cost"
                              : "non-finite residual";
        return summary;
      }
      fraction *= 0.5;
      ++halvings;
      problem.RestoreState(saved);
      problem.Plus(fraction * step);
      evaluate();
      ++summary.evaluations;
      new_rms = Merit(problem, residuals);
    }
    summary.rms_history.push_back(robust ? Rms(residuals) : new_rms);
    if (fraction == 1.0 && Converged(step, rms, new_rms, options)) {
      summary.termination = Termination::kConverged;
      summary.message = "converged";
      return summary;
    }
    rms = new_rms;
  }
  return summary;
}

SolverSummary LevenbergMarquardtOptimizer::Solve(LeastSquaresProblem& problem,
                                                 const SolverOptions& options) const {
  SolverSummary summary;
  summary.optimizer = Name();
  std::string why;
  if (!CanSolve(problem, &why)) {
    summary.message = why;
    return summary;
  }
  // With a robust loss: the robust cost, and the normal equations of iteratively reweighted
  // least squares at each accepted point (rms_history stays the plain RMS). From the stored
  // Jacobian, as before the normal equations were accumulated without it: the stopping rule's
  // relative RMS change is decided near the residuals' round-off, and summed in another order
  // the normal equations moved the last update of some refinements by one iteration (the
  // printed iteration counts of `calibrate --optimizer levenberg-marquardt`).
  const bool robust = problem.loss() != nullptr;
  Eigen::VectorXd r, trial_r, g;
  Eigen::MatrixXd J, JtJ;
  const auto evaluate = [&] {  // r, JtJ and g at the current point
    problem.Evaluate(&r, &J);
    if (robust) {
      WeightedNormal(problem, r, J, &JtJ, &g);
    } else {
      JtJ = NormalMatrix(J);
      g = J.transpose() * r;
    }
  };
  evaluate();
  ++summary.evaluations;
  double cost = problem.Cost(r);
  summary.rms_history.push_back(Rms(r));
  summary.termination = Termination::kMaxIterations;
  summary.message = "max-iterations";

  // Damping relative to the (Marquardt-scaled) normal matrix. Calibration problems are
  // nearly linear near their start but ill-conditioned (scaled normal-matrix condition up to
  // ~1e8): a large initial damping would throttle the weak directions for many iterations,
  // so start almost at Gauss-Newton and let rejected steps raise it.
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
  Eigen::VectorXd step;
  std::vector<Eigen::VectorXd> saved;  // the point before a step (its storage reused)
  double lambda = 1e-9;
  double nu = 2.0;
  int rejections = 0;
  while (summary.iterations < options.max_iterations && rejections < 60) {
    const Eigen::VectorXd scaling =
        JtJ.diagonal().cwiseMax(1e-12 * std::max(JtJ.diagonal().maxCoeff(), 1e-300));
    Eigen::MatrixXd A = JtJ;
    A.diagonal() += lambda * scaling;
    SolveNormal(A, g, &ldlt, &step);
    step = -step;
    if (!step.allFinite()) {
      summary.termination = Termination::kFailure;
      summary.message = "non-finite Levenberg-Marquardt step";
      return summary;
    }
    problem.SaveState(&saved);
    problem.Plus(step);
    problem.Evaluate(&trial_r, nullptr);
    ++summary.evaluations;
    const double trial_cost = problem.Cost(trial_r);
    // Predicted decrease of the quadratic model: -(g.step + 1/2 step' JtJ step).
    const double predicted = -(g.dot(step) + 0.5 * step.dot(JtJ * step));
    const double rho = predicted > 0 ? (cost - trial_cost) / predicted : -1.0;
    if (std::isfinite(trial_cost) && trial_cost <= cost && rho > 0) {
      ++summary.iterations;
      rejections = 0;
      const double merit_before = Merit(problem, r);
      evaluate();
      ++summary.evaluations;
      summary.rms_history.push_back(Rms(r));
      cost = problem.Cost(r);
      lambda = std::max(1e-15, lambda * std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)));
      nu = 2.0;
      if (Converged(step, merit_before, Merit(problem, r), options)) {
        summary.termination = Termination::kConverged;
        summary.message = "converged";
        return summary;
      }
    } else {
      problem.RestoreState(saved);
      ++rejections;
      // A rejected step below the tolerance: no update can improve the cost any more.
      if (step.lpNorm<Eigen::Infinity>() < options.step_tolerance) {
        summary.termination = Termination::kConverged;
        summary.message = "converged";
        return summary;
      }
      lambda = std::max(lambda * nu, 1e-6);  // a rejected step: damp for real
      nu *= 2.0;
    }
  }
  if (rejections >= 60) {
    summary.termination = Termination::kFailure;
    summary.message = "no step reduces the cost";
  }
  return summary;
}

}  // namespace pkmcal
