#include "pkmcal/plugins/nlopt_optimizer.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlopt.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/manifold.h"
#include "pkmcal/framework/parameter_block.h"

namespace pkmcal {

namespace {

// Fixed before every nlopt_optimize, so randomised algorithms (LN_PRAXIS) repeat bit for bit.
constexpr unsigned long kRandomSeed = 20240611UL;
// Evaluations per round: 200 (n + 1).
constexpr int kEvaluationsPerParameter = 200;
// First step of each coordinate (m or rad): calibration corrections are ~1e-3, so 1e-4 probes
// inside the basin without jumping across it; NLopt grows it as needed.
constexpr double kInitialStep = 1e-4;
// Central-difference step (tangent units) for the chart-transport matrix: balances the
// truncation error (h^2) and the rounding error (eps / h), ~1e-11 relative.
constexpr double kTransportStep = 1e-5;
// Max-norm of the gradient NLopt sees at each round's base (see Objective::BeginRound): a
// quasi-Newton method's first step, from an identity Hessian, is then about one calibration
// correction (m or rad).
constexpr double kGradientScale = 1e-3;

bool StartsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

bool IsLocalName(const std::string& name) {
  return StartsWith(name, "LD_") || StartsWith(name, "LN_");
}

bool IsAuglag(nlopt_algorithm a) {
  return a == NLOPT_LD_AUGLAG || a == NLOPT_LD_AUGLAG_EQ || a == NLOPT_LN_AUGLAG ||
         a == NLOPT_LN_AUGLAG_EQ;
}

std::string ValidNames() {
  std::vector<std::string> names;
  for (const std::string& a : NloptOptimizer::LocalAlgorithms()) names.push_back("nlopt:" + a);
  return fmt::format("{}", fmt::join(names, ", "));
}

// "NLOPT_ROUNDOFF_LIMITED (-4)".
std::string ResultText(nlopt_result result) {
  const char* text = nlopt_result_to_string(result);
  return fmt::format("NLOPT_{} ({})", text ? text : "UNKNOWN", static_cast<int>(result));
}

bool IsSuccess(nlopt_result r) {
  return r == NLOPT_SUCCESS || r == NLOPT_STOPVAL_REACHED || r == NLOPT_FTOL_REACHED ||
         r == NLOPT_XTOL_REACHED;
}

double RmsOfCost(double cost, int num_residuals) {
  return num_residuals > 0 ? std::sqrt(2.0 * cost / num_residuals) : 0.0;
}

// The cost 1/2 |r(Plus(base, delta))|^2 in one chart, and the bookkeeping of the best point.
class Objective {
 public:
  // A free block's slice of the tangent vector.
  struct Chart {
    const ParameterBlock* block = nullptr;
    int offset = 0;
    int size = 0;
    bool euclidean = false;  // Plus is addition: the chart transport is the identity
  };

  Objective(LeastSquaresProblem& problem, SolverSummary& summary)
      : problem_(problem), summary_(summary) {
    int offset = 0;
    for (const std::string& name : problem.FreeBlocks()) {
      const ParameterBlock& block = problem.store().Get(name);
      Chart chart;
      chart.block = &block;
      chart.offset = offset;
      chart.size = block.manifold->TangentSize();
      chart.euclidean = dynamic_cast<const EuclideanManifold*>(block.manifold.get()) != nullptr;
      charts_.push_back(chart);
      offset += chart.size;
    }
  }

  // Evaluates the starting point; false (and failure()) if it is not finite or throws.
  bool Start() {
    best_state_ = problem_.SaveState();
    try {
      problem_.Evaluate(&r_, nullptr);
    } catch (const std::exception& e) {
      failure_ = fmt::format("the residuals threw at the starting point: {}", e.what());
      ++summary_.evaluations;
      return false;
    }
    ++summary_.evaluations;
    best_cost_ = problem_.Cost(r_);
    summary_.rms_history.push_back(HistoryRms(best_cost_));
    if (!std::isfinite(best_cost_)) {
      failure_ = "non-finite residual (NaN or inf) at the starting point";
      return false;
    }
    return true;
  }

  enum class RoundStart { kReady, kStationary, kFailed };

  // A new chart around the best point so far, for the NLopt run attached next. For gradient-
  // based algorithms NLopt sees the cost scaled so that its gradient at the base has max-norm
  // kGradientScale: LD_LBFGS and LD_TNEWTON (Luksan's codes) stop on an absolute test,
  // gradient max-norm below 1e-8, which the bare gradient of a calibration (residuals ~1e-5 m)
  // meets far from the minimiser; quasi-Newton methods, which start from an identity Hessian,
  // take a first step of about kGradientScale. Costs one evaluation with J per round.
  RoundStart BeginRound(bool with_gradient) {
    opt_ = nullptr;
    base_ = best_state_;
    round_start_cost_ = best_cost_;
    round_step_ = 0.0;
    round_evaluations_ = 0;
    scale_ = 1.0;
    if (!with_gradient) return RoundStart::kReady;
    ++summary_.evaluations;
    try {
      problem_.RestoreState(base_);
      problem_.Evaluate(&r_, &J_);
    } catch (const std::exception& e) {
      failure_ = "the objective threw at evaluation " + std::to_string(summary_.evaluations) +
                 ": " + e.what();
      return RoundStart::kFailed;
    }
    const double g_max = (J_.transpose() * WeightedResiduals()).lpNorm<Eigen::Infinity>();
    if (!std::isfinite(g_max)) {
      failure_ = "non-finite gradient at evaluation " + std::to_string(summary_.evaluations);
      return RoundStart::kFailed;
    }
    if (g_max < std::numeric_limits<double>::min()) return RoundStart::kStationary;
    scale_ = kGradientScale / g_max;
    return RoundStart::kReady;
  }

  double Evaluate(unsigned n, const double* x, double* grad) {
    ++summary_.evaluations;
    ++round_evaluations_;
    try {
      problem_.RestoreState(base_);
      const Eigen::VectorXd delta = Eigen::Map<const Eigen::VectorXd>(x, n);
      problem_.Plus(delta);
      problem_.Evaluate(&r_, grad ? &J_ : nullptr);
      const double cost = problem_.Cost(r_);
      if (!std::isfinite(cost)) {
        return Stop(n, grad,
                    "non-finite residual (NaN or inf) at evaluation " +
                        std::to_string(summary_.evaluations));
      }
      if (grad) {
        Eigen::Map<Eigen::VectorXd> g(grad, n);
        g = scale_ * ChartGradient(delta);
        if (!g.allFinite()) {
          return Stop(n, grad,
                      "non-finite gradient at evaluation " + std::to_string(summary_.evaluations));
        }
      }
      if (cost < best_cost_) {
        best_cost_ = cost;
        best_state_ = problem_.SaveState();
        round_step_ = delta.lpNorm<Eigen::Infinity>();
        ++summary_.iterations;
        summary_.rms_history.push_back(HistoryRms(cost));
      }
      return scale_ * cost;
    } catch (const std::exception& e) {
      return Stop(n, grad,
                  "the objective threw at evaluation " + std::to_string(summary_.evaluations) +
                      ": " + e.what());
    } catch (...) {
      return Stop(n, grad,
                  "the objective threw an unknown exception at evaluation " +
                      std::to_string(summary_.evaluations));
    }
  }

  void Attach(nlopt_opt opt) { opt_ = opt; }

  static double Callback(unsigned n, const double* x, double* grad, void* data) {
    return static_cast<Objective*>(data)->Evaluate(n, x, grad);
  }

  void RestoreBest() { problem_.RestoreState(best_state_); }

  // The contract's stopping rule for the round's net update (Plus(base, delta_best)).
  bool RoundMet(const SolverOptions& options) const {
    if (round_step_ < options.step_tolerance) return true;
    const double before = RmsOfCost(round_start_cost_, problem_.NumResiduals());
    const double after = RmsOfCost(best_cost_, problem_.NumResiduals());
    return std::abs(before - after) / std::max(before, 1e-300) < options.relative_rms_tolerance;
  }

  // A cost too small to scale by (below the smallest normal double): the global minimum.
  bool AtZero() const { return best_cost_ < std::numeric_limits<double>::min(); }
  const std::string& failure() const { return failure_; }
  int round_evaluations() const { return round_evaluations_; }
  const std::vector<Eigen::VectorXd>& base() const { return base_; }

  const std::vector<Chart>& charts() const { return charts_; }

 private:
  // The residuals r_ times their IRLS weights: J^T of it is the gradient of the cost, robust
  // (sum of rho'(|r_row|^2) J_row^T r_row) or not (J^T r).
  Eigen::VectorXd WeightedResiduals() const {
    if (!problem_.loss()) return r_;
    return problem_.ResidualWeights(r_).cwiseProduct(r_);
  }
  // What rms_history records at cost `cost` (r_ evaluated there): the RMS of the residuals.
  double HistoryRms(double cost) const {
    if (!problem_.loss()) return RmsOfCost(cost, problem_.NumResiduals());
    return r_.size() > 0 ? std::sqrt(r_.squaredNorm() / static_cast<double>(r_.size())) : 0.0;
  }

  double Stop(unsigned n, double* grad, std::string why) {
    if (failure_.empty()) failure_ = std::move(why);
    if (grad) std::fill(grad, grad + n, 0.0);
    if (opt_) nlopt_force_stop(opt_);
    return HUGE_VAL;
  }

  // d f / d delta. J is tangent at x = Plus(base, delta) in x's own basis, i.e. it
  // differentiates r(Plus(x, e)) at e = 0. With e(delta') = Minus(Plus(base, delta'), x), the
  // chain rule gives d f / d delta = T^T J^T r, T = d e / d delta' at delta' = delta: identity
  // for Euclidean blocks and at delta = 0, else by central differences of the manifold maps.
  Eigen::VectorXd ChartGradient(const Eigen::VectorXd& delta) const {
    const Eigen::VectorXd g_x = J_.transpose() * WeightedResiduals();
    Eigen::VectorXd g = g_x;
    for (size_t b = 0; b < charts_.size(); ++b) {
      const Chart& chart = charts_[b];
      const Eigen::VectorXd delta_b = delta.segment(chart.offset, chart.size);
      if (chart.euclidean || delta_b.isZero(0.0)) continue;
      const Manifold& manifold = *chart.block->manifold;
      const Eigen::VectorXd& x_b = chart.block->value;
      Eigen::MatrixXd T(chart.size, chart.size);
      for (int k = 0; k < chart.size; ++k) {
        Eigen::VectorXd forward = delta_b, backward = delta_b;
        forward[k] += kTransportStep;
        backward[k] -= kTransportStep;
        T.col(k) = (manifold.Minus(manifold.Plus(base_[b], forward), x_b) -
                    manifold.Minus(manifold.Plus(base_[b], backward), x_b)) /
                   (2.0 * kTransportStep);
      }
      g.segment(chart.offset, chart.size) = T.transpose() * g_x.segment(chart.offset, chart.size);
    }
    return g;
  }

  LeastSquaresProblem& problem_;
  SolverSummary& summary_;
  std::vector<Chart> charts_;
  nlopt_opt opt_ = nullptr;
  std::vector<Eigen::VectorXd> base_, best_state_;
  double best_cost_ = HUGE_VAL;
  double round_start_cost_ = HUGE_VAL;
  double scale_ = 1.0;
  double round_step_ = 0.0;
  int round_evaluations_ = 0;
  std::string failure_;
  Eigen::VectorXd r_;
  Eigen::MatrixXd J_;
};

using OptPtr = std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)>;

// Stopping criteria of one round; throws Error naming the setting NLopt refused.
void Check(nlopt_opt opt, nlopt_result result, const char* what) {
  if (result < 0) {
    const char* detail = nlopt_get_errmsg(opt);
    throw Error(fmt::format("nlopt: {} setting {}{}{}", ResultText(result), what,
                            detail ? ": " : "", detail ? detail : ""));
  }
}

void SetStoppingCriteria(nlopt_opt opt, unsigned n, const SolverOptions& options) {
  const std::vector<double> xtol(n, std::max(options.step_tolerance, 0.0));
  // xtol_abs is always set: it also avoids NLopt 2.7.1's crash in the AUGLAG family.
  Check(opt, nlopt_set_xtol_abs(opt, xtol.data()), "xtol_abs");
  Check(opt, nlopt_set_ftol_rel(opt, std::max(options.relative_rms_tolerance, 0.0)), "ftol_rel");
  Check(opt, nlopt_set_maxeval(opt, kEvaluationsPerParameter * static_cast<int>(n + 1)), "maxeval");
  const std::vector<double> step(n, kInitialStep);
  Check(opt, nlopt_set_initial_step(opt, step.data()), "initial_step");
}

OptPtr MakeRound(nlopt_algorithm algorithm, Objective& objective, const SolverOptions& options,
                 unsigned n) {
  OptPtr opt(nlopt_create(algorithm, n), &nlopt_destroy);
  if (!opt) throw Error("nlopt: could not create the optimizer");
  SetStoppingCriteria(opt.get(), n, options);
  if (IsAuglag(algorithm)) {
    const bool derivative = algorithm == NLOPT_LD_AUGLAG || algorithm == NLOPT_LD_AUGLAG_EQ;
    OptPtr local(nlopt_create(derivative ? NLOPT_LD_LBFGS : NLOPT_LN_BOBYQA, n), &nlopt_destroy);
    if (!local) throw Error("nlopt: could not create the subsidiary optimizer");
    SetStoppingCriteria(local.get(), n, options);
    Check(opt.get(), nlopt_set_local_optimizer(opt.get(), local.get()), "local_optimizer");
  }
  // Box bounds of Euclidean blocks, in tangent coordinates around the round's base point.
  std::vector<double> lower(n, -HUGE_VAL), upper(n, HUGE_VAL);
  bool bounded = false;
  const auto& charts = objective.charts();
  for (size_t b = 0; b < charts.size(); ++b) {
    const auto& chart = charts[b];
    if (!chart.euclidean) continue;
    const ParameterBlock& block = *chart.block;
    for (int i = 0; i < chart.size; ++i) {
      if (block.lower) {
        lower[chart.offset + i] = std::min((*block.lower)[i] - objective.base()[b][i], 0.0);
        bounded = true;
      }
      if (block.upper) {
        upper[chart.offset + i] = std::max((*block.upper)[i] - objective.base()[b][i], 0.0);
        bounded = true;
      }
    }
  }
  if (bounded) {
    Check(opt.get(), nlopt_set_lower_bounds(opt.get(), lower.data()), "lower_bounds");
    Check(opt.get(), nlopt_set_upper_bounds(opt.get(), upper.data()), "upper_bounds");
  }
  Check(opt.get(), nlopt_set_min_objective(opt.get(), &Objective::Callback, &objective),
        "min_objective");
  return opt;
}

}  // namespace

std::vector<std::string> NloptOptimizer::LocalAlgorithms() {
  std::vector<std::string> names;
  for (int a = 0; a < NLOPT_NUM_ALGORITHMS; ++a) {
    const auto algorithm = static_cast<nlopt_algorithm>(a);
    if (algorithm == NLOPT_LD_LBFGS_NOCEDAL) continue;  // not compiled into NLopt 2.7
    const char* name = nlopt_algorithm_to_string(algorithm);
    if (name && IsLocalName(name)) names.emplace_back(name);
  }
  return names;
}

NloptOptimizer::NloptOptimizer(const std::string& algorithm) : algorithm_(algorithm) {
  if (StartsWith(algorithm, "NLOPT_")) {
    throw UsageError(
        fmt::format("unknown NLopt algorithm '{}': drop the NLOPT_ prefix (nlopt:{}); valid: {}",
                    algorithm, algorithm.substr(6), ValidNames()));
  }
  // The name is looked up here rather than with nlopt_algorithm_from_string, which returns
  // -1 for an unknown name as an nlopt_algorithm: a value outside the enumeration, whose mere
  // load is undefined behaviour (clang's -fsanitize=enum reports it).
  int index = -1;
  for (int a = 0; a < NLOPT_NUM_ALGORITHMS && index < 0; ++a) {
    const char* name = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(a));
    if (name && algorithm == name) index = a;
  }
  if (index < 0) {
    throw UsageError(
        fmt::format("unknown NLopt algorithm '{}' (valid: {})", algorithm, ValidNames()));
  }
  const auto id = static_cast<nlopt_algorithm>(index);
  if (id == NLOPT_LD_LBFGS_NOCEDAL) {
    throw UsageError(fmt::format(
        "NLopt algorithm '{}' is not compiled into this NLopt; use nlopt:LD_LBFGS (valid: {})",
        algorithm, ValidNames()));
  }
  if (id == NLOPT_AUGLAG || id == NLOPT_AUGLAG_EQ) {
    throw UsageError(fmt::format(
        "NLopt algorithm '{}' needs a subsidiary optimizer; use nlopt:LD_{} or nlopt:LN_{} "
        "(valid: {})",
        algorithm, algorithm, algorithm, ValidNames()));
  }
  if (!IsLocalName(algorithm)) {
    throw UsageError(fmt::format(
        "NLopt algorithm '{}' is a global optimizer; only local algorithms (LD_*, LN_*) refine "
        "a calibration from its start (valid: {})",
        algorithm, ValidNames()));
  }
  algorithm_id_ = static_cast<int>(id);
}

std::string NloptOptimizer::Name() const { return "nlopt:" + algorithm_; }

bool NloptOptimizer::UsesGradient() const { return StartsWith(algorithm_, "LD_"); }

SolverSummary NloptOptimizer::Solve(LeastSquaresProblem& problem,
                                    const SolverOptions& options) const {
  SolverSummary summary;
  summary.optimizer = Name();
  std::string why;
  if (!CanSolve(problem, &why)) {
    summary.message = why;
    return summary;
  }
  const auto n = static_cast<unsigned>(problem.TangentSize());
  const auto algorithm = static_cast<nlopt_algorithm>(algorithm_id_);
  Objective objective(problem, summary);
  auto fail = [&](std::string message) {
    objective.RestoreBest();
    summary.termination = Termination::kFailure;
    summary.message = std::move(message);
    return summary;
  };
  if (!objective.Start()) return fail(objective.failure());

  summary.termination = Termination::kMaxIterations;
  summary.message = "max-iterations";
  // One round is one update of the base point: max_iterations bounds the rounds.
  const int rounds = options.max_iterations;
  nlopt_result last = NLOPT_MAXEVAL_REACHED;
  for (int round = 0; round < rounds; ++round) {
    if (objective.AtZero()) {  // a sum of squares cannot go below 0
      summary.termination = Termination::kConverged;
      summary.message = "converged";
      return summary;
    }
    switch (objective.BeginRound(UsesGradient())) {
      case Objective::RoundStart::kFailed:
        return fail(objective.failure());
      case Objective::RoundStart::kStationary:
        summary.termination = Termination::kConverged;
        summary.message = "converged";
        return summary;
      case Objective::RoundStart::kReady:
        break;
    }
    OptPtr opt(nullptr, &nlopt_destroy);
    try {
      opt = MakeRound(algorithm, objective, options, n);
    } catch (const std::exception& e) {
      return fail(e.what());
    }
    objective.Attach(opt.get());
    std::vector<double> delta(n, 0.0);
    double cost = 0.0;
    nlopt_srand(kRandomSeed);
    const nlopt_result result = nlopt_optimize(opt.get(), delta.data(), &cost);
    objective.RestoreBest();
    if (!objective.failure().empty()) {
      return fail(fmt::format("nlopt: {}: {}", ResultText(result), objective.failure()));
    }
    if (result == NLOPT_INVALID_ARGS || result == NLOPT_OUT_OF_MEMORY ||
        objective.round_evaluations() == 0) {
      const char* detail = nlopt_get_errmsg(opt.get());
      return fail(fmt::format("nlopt: {}{}{}", ResultText(result), detail ? ": " : "",
                              detail ? detail : ""));
    }
    last = result;
    if (objective.RoundMet(options)) {
      summary.termination = Termination::kConverged;
      summary.message = "converged";
      return summary;
    }
  }
  // Out of rounds. A success code here is not convergence: the round still moved the point by
  // more than the step tolerance, so NLopt's stop was premature (LN_COBYLA in a narrow valley
  // shrinks its trust region to xtol while still descending).
  if (IsSuccess(last) || last == NLOPT_MAXEVAL_REACHED || last == NLOPT_MAXTIME_REACHED) {
    summary.termination = Termination::kMaxIterations;
    if (rounds > 0) {
      summary.detail = fmt::format("nlopt: {} in the last of {} rounds", ResultText(last), rounds);
    }
    summary.message =
        summary.detail.empty() ? "max-iterations" : "max-iterations (" + summary.detail + ")";
  } else {
    summary.termination = Termination::kFailure;
    summary.message = fmt::format("nlopt: {}", ResultText(last));
  }
  return summary;
}

void RegisterNloptOptimizers(OptimizerRegistry& registry) {
  registry.RegisterFamily(
      "nlopt:",
      [](const std::string& algorithm) -> std::unique_ptr<Optimizer> {
        return std::make_unique<NloptOptimizer>(algorithm);
      },
      {"nlopt:LD_SLSQP", "nlopt:LD_LBFGS", "nlopt:LD_MMA", "nlopt:LD_CCSAQ", "nlopt:LD_TNEWTON",
       "nlopt:LN_BOBYQA", "nlopt:LN_COBYLA", "nlopt:LN_NELDERMEAD", "nlopt:LN_SBPLX"});
}

}  // namespace pkmcal
