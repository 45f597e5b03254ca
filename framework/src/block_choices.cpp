#include "pkmcal/framework/block_choices.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <cmath>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/identification_analysis.h"

namespace pkmcal {

bool MatchesBlockPattern(std::string_view pattern, std::string_view name) {
  // Iterative glob with backtracking to the last '*'.
  size_t p = 0, n = 0, star = std::string_view::npos, resume = 0;
  while (n < name.size()) {
    if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      resume = n;
    } else if (p < pattern.size() && pattern[p] == name[n]) {
      ++p;
      ++n;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      n = ++resume;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

BlockPrior::BlockPrior(std::string block, Eigen::VectorXd centre, double sigma,
                       std::shared_ptr<const Manifold> manifold,
                       std::shared_ptr<const double> scale)
    : block_(std::move(block)),
      centre_(std::move(centre)),
      sigma_(sigma),
      manifold_(std::move(manifold)),
      scale_(std::move(scale)) {
  if (!(std::isfinite(sigma_) && sigma_ > 0.0)) {
    throw Error(fmt::format("prior on '{}': sigma {} is not finite and positive", block_, sigma_));
  }
  if (centre_.size() != manifold_->AmbientSize()) {
    throw Error(fmt::format("prior on '{}': centre has {} values, the block {}", block_,
                            centre_.size(), manifold_->AmbientSize()));
  }
}

void BlockPrior::Evaluate(const double* const* blocks, double* residuals,
                          double* const* jacobians) const {
  const int ambient = manifold_->AmbientSize(), tangent = manifold_->TangentSize();
  const Eigen::Map<const Eigen::VectorXd> x(blocks[0], ambient);
  const double weight = *scale_ / sigma_;
  // -Minus(centre, x): the way from the centre to x in x's own tangent coordinates, so its
  // derivative with respect to x's tangent is the identity (to second order on a manifold).
  const Eigen::VectorXd r = -weight * manifold_->Minus(centre_, x);
  Eigen::Map<Eigen::VectorXd>(residuals, tangent) = r;
  if (jacobians && jacobians[0]) {
    const Eigen::MatrixXd P = manifold_->PlusJacobian(x);  // ambient x tangent
    // Row-major residuals x ambient: weight * (P^T P)^-1 P^T, so that J P = weight * I.
    const Eigen::MatrixXd J = weight * (P.transpose() * P).ldlt().solve(P.transpose());
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        jacobians[0], tangent, ambient) = J;
  }
}

Eigen::VectorXd BlockPrior::Deviation(const Eigen::VectorXd& value) const {
  return manifold_->Minus(value, centre_);
}

AppliedChoices ApplyBlockChoices(const BlockChoices& choices, const ParameterStore& initial,
                                 LeastSquaresProblem& problem, std::set<std::string>* matched) {
  AppliedChoices applied;
  applied.data_residuals = problem.NumResiduals();
  if (choices.empty()) return applied;
  ParameterStore& store = problem.store();
  for (const std::string& name : store.Names()) {
    for (const std::string& pattern : choices.fixed) {
      if (MatchesBlockPattern(pattern, name)) matched->insert(pattern);
    }
    for (const BlockPriorSpec& prior : choices.priors) {
      if (MatchesBlockPattern(prior.pattern, name)) matched->insert(prior.pattern);
    }
  }
  const std::vector<std::string> free = problem.FreeBlocks();
  for (const std::string& name : free) {
    const bool fixed =
        std::any_of(choices.fixed.begin(), choices.fixed.end(),
                    [&](const std::string& p) { return MatchesBlockPattern(p, name); });
    if (!fixed) continue;
    problem.SetFixed(name);
    ParameterBlock& block = store.Get(name);
    if (initial.Has(name) && initial.Get(name).value.size() == block.value.size()) {
      block.value = initial.Get(name).value;
    }
    applied.fixed.push_back(name);
  }
  problem.Invalidate();
  applied.data_residuals = problem.NumResiduals();
  for (const std::string& name : problem.FreeBlocks()) {
    const auto prior =
        std::find_if(choices.priors.begin(), choices.priors.end(),
                     [&](const BlockPriorSpec& p) { return MatchesBlockPattern(p.pattern, name); });
    if (prior == choices.priors.end()) continue;
    ParameterBlock& block = store.Get(name);
    const Eigen::VectorXd centre =
        initial.Has(name) && initial.Get(name).value.size() == block.value.size()
            ? initial.Get(name).value
            : block.value;
    auto term = std::make_shared<const BlockPrior>(name, centre, prior->sigma, block.manifold,
                                                   applied.scale);
    problem.AddTermOnBlocks(term, {&block});
    applied.priors.push_back(std::move(term));
  }
  return applied;
}

namespace {

// The data residuals' scale, s^2 = |r_data|^2 / (m - n) (m when m <= n).
double DataResidualScale(const LeastSquaresProblem& problem, int data_residuals) {
  Eigen::VectorXd r;
  problem.Evaluate(&r, nullptr);
  const double sum = r.head(data_residuals).squaredNorm();
  const int dof = data_residuals - problem.TangentSize();
  return std::sqrt(sum / std::max(dof > 0 ? dof : data_residuals, 1));
}

}  // namespace

SolverSummary SolveWithPriors(const Optimizer& optimizer, LeastSquaresProblem& problem,
                              const SolverOptions& options, const BlockChoices& choices,
                              const AppliedChoices& applied) {
  const bool known = choices.residual_scale > 0.0;
  double scale = known ? choices.residual_scale : 0.0;
  bool data_scale = false;
  if (!known) {
    // Where the data alone determine the sub-problem, their own fit gives the residual scale:
    // a scale estimated with the priors in place would grow with a prior the data disagree
    // with, and so strengthen it.
    *applied.scale = 0.0;
    problem.Invalidate();
    if (!AnalyzeIdentification(problem, AnalysisDetail::kRankOnly).rank_deficient) {
      const std::vector<Eigen::VectorXd> start = problem.SaveState();
      const SolverSummary alone = optimizer.Solve(problem, options);
      if (alone.converged()) {
        scale = DataResidualScale(problem, applied.data_residuals);
        data_scale = scale > 0.0 && std::isfinite(scale);
      }
      problem.RestoreState(start);
      problem.Invalidate();
    }
    if (!data_scale) {  // the start's residuals: large, so the first pass leans on the priors
      Eigen::VectorXd r;
      problem.Evaluate(&r, nullptr);
      scale = applied.data_residuals > 0
                  ? r.head(applied.data_residuals).norm() / std::sqrt(applied.data_residuals)
                  : 1.0;
      if (!(scale > 0.0) || !std::isfinite(scale)) scale = 1e-6;
    }
  }
  SolverSummary total;
  double used = scale;
  for (int pass = 0; pass < 30; ++pass) {
    *applied.scale = used = scale;
    problem.Invalidate();
    const SolverSummary summary = optimizer.Solve(problem, options);
    if (pass == 0) {
      total = summary;
    } else {
      total.iterations += summary.iterations;
      total.evaluations += summary.evaluations;
      total.termination = summary.termination;
      total.message = summary.message;
      total.detail = summary.detail;
      total.rms_history.insert(total.rms_history.end(), summary.rms_history.begin() + 1,
                               summary.rms_history.end());
    }
    if (known || data_scale || !summary.converged()) break;
    const double next = DataResidualScale(problem, applied.data_residuals);
    const bool settled = std::abs(next - scale) <= 1e-6 * scale;
    scale = next > 0.0 ? next : scale;
    if (settled) break;
  }
  *applied.scale = used;  // the weights the solution was found with
  problem.Invalidate();
  return total;
}

void RestoreFixed(const BlockChoices& choices, const ParameterStore& initial,
                  ParameterStore& parameters) {
  for (const std::string& name : parameters.Names()) {
    if (!initial.Has(name)) continue;
    for (const std::string& pattern : choices.fixed) {
      if (MatchesBlockPattern(pattern, name)) {
        parameters.Get(name).value = initial.Get(name).value;
        break;
      }
    }
  }
}

namespace {

// k of a chain block's name "<chain><k>.<key>" (plan_building.h), 0 for other names.
int ChainNumber(const std::string& name) {
  const size_t dot = name.find('.');
  if (dot == std::string::npos || dot == 0) return 0;
  size_t first = dot;
  while (first > 0 && std::isdigit(static_cast<unsigned char>(name[first - 1]))) --first;
  if (first == dot || first == 0 || dot - first > 6) return 0;
  int number = 0;  // at most six digits: no overflow, no allocation
  for (size_t k = first; k < dot; ++k) number = 10 * number + (name[k] - '0');
  return number;
}

}  // namespace

std::vector<std::string> InheritedBlocks(const std::vector<std::string>& consumed,
                                         const std::set<std::string>& estimated,
                                         const LeastSquaresProblem& problem,
                                         const BlockChoices& choices, int limb) {
  std::vector<std::string> inherited;
  const std::vector<std::string>& free = problem.FreeBlocks();
  for (const std::string& name : consumed) {
    if (limb > 0 && ChainNumber(name) > 0 && ChainNumber(name) != limb) continue;
    if (!estimated.count(name) || std::find(free.begin(), free.end(), name) != free.end()) continue;
    if (std::any_of(choices.fixed.begin(), choices.fixed.end(),
                    [&](const std::string& p) { return MatchesBlockPattern(p, name); })) {
      continue;
    }
    inherited.push_back(name);
  }
  return inherited;
}

void CheckChoicesMatched(const BlockChoices& choices, const std::vector<std::string>& names,
                         const std::set<std::string>& matched) {
  const auto check = [&](const std::string& pattern, const std::string& option) {
    if (matched.count(pattern)) return;
    for (const std::string& name : names) {
      if (MatchesBlockPattern(pattern, name)) return;
    }
    std::string some;
    for (size_t k = 0; k < names.size() && k < 6; ++k) some += (k ? ", " : "") + names[k];
    throw Error(fmt::format(
        "{} '{}': no parameter block of this mechanism's plan has that name (blocks are named "
        "as the report's std_dev keys: {}{})",
        option, Excerpt(pattern), some, names.size() > 6 ? ", ..." : ""));
  };
  for (const std::string& pattern : choices.fixed) check(pattern, "--fix");
  for (const BlockPriorSpec& prior : choices.priors) check(prior.pattern, "--prior");
}

std::vector<PriorOutcome> PriorOutcomes(
    const LeastSquaresProblem& problem, const AppliedChoices& applied,
    const std::vector<std::pair<std::string, std::vector<double>>>& std_dev_by_block) {
  std::vector<PriorOutcome> outcomes;
  for (const auto& prior : applied.priors) {
    PriorOutcome outcome;
    outcome.block = prior->block();
    outcome.sigma = prior->sigma();
    const Eigen::VectorXd d = prior->Deviation(problem.store().Get(prior->block()).value);
    outcome.deviation.assign(d.data(), d.data() + d.size());
    const std::vector<double>* sd = nullptr;
    for (const auto& [name, values] : std_dev_by_block) {
      if (name == prior->block()) sd = &values;
    }
    const double sigma2 = prior->sigma() * prior->sigma();
    for (Eigen::Index k = 0; k < d.size(); ++k) {
      const double posterior = sd && k < static_cast<Eigen::Index>(sd->size()) &&
                                       std::isfinite((*sd)[static_cast<size_t>(k)])
                                   ? (*sd)[static_cast<size_t>(k)]
                                   : 0.0;
      // The floor keeps a prior the data do not inform at all (sd = sigma) finite.
      const double spread = std::sqrt(std::max(sigma2 - posterior * posterior, 1e-6 * sigma2));
      outcome.pull = std::max(outcome.pull, std::abs(d[k]) / spread);
    }
    outcomes.push_back(std::move(outcome));
  }
  return outcomes;
}

}  // namespace pkmcal
