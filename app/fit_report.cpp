#include "fit_report.h"

#include <fmt/format.h>

#include <cmath>

#include "command_support.h"
#include "json_numbers.h"
#include "pkmcal/framework/error.h"

namespace pkmcal::app {
namespace {

nlohmann::json Where(const FitPlace& where) {
  return {{"stage", where.stage}, {"limb", where.limb}};
}

}  // namespace

double PositiveOption(const std::string& option, const std::string& text) {
  const std::optional<double> value = ParseFiniteNumber(text);
  if (!value || !(*value > 0.0)) {
    throw UsageError(fmt::format("{}: '{}' is not a finite number > 0", option, Excerpt(text)));
  }
  return *value;
}

BlockChoices ParseBlockChoices(const CalibrateOptions& options) {
  BlockChoices choices;
  for (const std::string& name : options.fix) {
    if (name.empty()) throw UsageError("--fix: an empty block name");
    choices.fixed.push_back(name);
  }
  for (const std::string& text : options.prior) {
    const size_t equals = text.rfind('=');
    if (equals == std::string::npos || equals == 0) {
      throw UsageError(fmt::format("--prior: '{}' is not NAME=SIGMA", Excerpt(text)));
    }
    choices.priors.push_back(
        {text.substr(0, equals),
         PositiveOption("--prior " + Excerpt(text.substr(0, equals)), text.substr(equals + 1))});
  }
  return choices;
}

std::optional<TrackerNoise> ParseTrackerNoise(const CalibrateOptions& options) {
  if (options.sigma.empty()) {
    if (!options.sigma_rad.empty()) throw UsageError("--sigma-rad: needs --sigma as well");
    return std::nullopt;
  }
  TrackerNoise noise;
  noise.sigma = PositiveOption("--sigma", options.sigma);
  if (!options.sigma_rad.empty())
    noise.sigma_rad = PositiveOption("--sigma-rad", options.sigma_rad);
  return noise;
}

nlohmann::json FitJson(const FitVerdict& verdict, const CalibrationResult& result,
                       const std::optional<TrackerNoise>& noise) {
  nlohmann::json fit = nlohmann::json::object();
  fit["noise_declared"] = verdict.options.noise_declared;
  if (noise) {
    fit["sigma_m"] = noise->sigma;
    if (noise->sigma_rad > 0.0) fit["sigma_rad"] = noise->sigma_rad;
  }
  fit["false_alarm"] = verdict.options.false_alarm;
  fit["consistent"] = verdict.options.noise_declared && !verdict.noise.empty()
                          ? nlohmann::json(verdict.NoiseConsistent())
                          : nlohmann::json(nullptr);
  nlohmann::json tests = nlohmann::json::array();
  for (const NoiseTest& t : verdict.noise) {
    nlohmann::json entry = Where(t.where);
    entry.update({{"residuals", t.residuals},
                  {"parameters", t.parameters},
                  {"dof", t.dof},
                  {"chi2", FiniteJson(t.chi2)},
                  {"ratio", FiniteJson(t.ratio)},
                  {"p_upper", FiniteJson(t.p_upper)},
                  {"p_lower", FiniteJson(t.p_lower)},
                  {"too_large", t.too_large},
                  {"too_small", t.too_small}});
    tests.push_back(entry);
  }
  fit["noise"] = tests;
  nlohmann::json trends = nlohmann::json::array();
  for (const TrendFinding& f : verdict.trends) {
    nlohmann::json entry = Where(f.where);
    entry.update({{"input", fmt::format("q{}", f.input)},
                  {"series", f.series + 1},
                  {"F", FiniteJson(f.test.F)},
                  {"p", FiniteJson(f.test.p)}});
    trends.push_back(entry);
  }
  fit["trend_tests"] = verdict.trend_tests;
  fit["trends"] = trends;
  nlohmann::json weak = nlohmann::json::array();
  for (const WeakParameter& w : verdict.weak) {
    nlohmann::json entry = Where(w.where);
    entry.update({{"parameter", w.name}, {"std_dev", FiniteJson(w.std_dev)}});
    weak.push_back(entry);
  }
  fit["sd_tolerance"] = verdict.options.sd_tolerance;
  fit["weak"] = weak;
  nlohmann::json correlated = nlohmann::json::array();
  for (const StrongCorrelation& c : verdict.correlated) {
    nlohmann::json entry = Where(c.where);
    entry.update({{"parameters", {c.first, c.second}}, {"correlation", FiniteJson(c.correlation)}});
    correlated.push_back(entry);
  }
  fit["correlated"] = correlated;
  nlohmann::json priors = nlohmann::json::array(), fixed = nlohmann::json::array();
  for (const StageReport& stage : result.stages) {
    for (const SubProblemReport& part : stage.parts) {
      for (const PriorOutcome& prior : part.priors) {
        priors.push_back({{"stage", stage.name},
                          {"limb", part.limb},
                          {"block", prior.block},
                          {"sigma", prior.sigma},
                          {"deviation", prior.deviation},
                          {"pull", FiniteJson(prior.pull)},
                          {"tension", prior.pull > kPriorTension}});
      }
      if (!part.fixed.empty()) {
        fixed.push_back({{"stage", stage.name}, {"limb", part.limb}, {"blocks", part.fixed}});
      }
    }
  }
  fit["priors"] = priors;
  fit["fixed"] = fixed;
  return fit;
}

}  // namespace pkmcal::app
