// `pkmcal plan-poses`: the N configurations to measure that determine the mechanism's
// calibration plan best (the predicted pose error over the candidates, from a D-optimal start:
// pose_selection.h), with the predicted
// accuracy of the chosen set beside a regular grid of the same size (docs/pose-planning.md).

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "command_support.h"
#include "commands.h"
#include "json_numbers.h"
#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/inputs_csv.h"
#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/pose_selection.h"
#include "pkmcal/framework/simulation.h"
#include "progress.h"

namespace pkmcal::app {
namespace {

// The default candidate grid: the most levels per input, at most 9, with at most 1000 rows.
int DefaultCandidateLevels(int actuators) {
  int levels = 2;
  while (levels < 9 && std::pow(levels + 1, actuators) <= 1000.0) ++levels;
  return levels;
}

struct DesignSummary {
  std::string source = "i-optimal";  // how the set was found
  bool determined = false;
  std::string undetermined;  // the part it does not determine, if any
  int rows = 0;
  double criterion = 0.0;
  size_t poses = 0, fk_failures = 0;
  ErrorStatistics position, orientation;
};

DesignSummary Summarise(const std::vector<PoseSigma>& sigmas) {
  DesignSummary summary;
  std::vector<double> position, orientation;
  for (const PoseSigma& s : sigmas) {
    if (!s.converged) continue;
    position.push_back(s.position_m);
    orientation.push_back(s.orientation_rad);
  }
  summary.poses = sigmas.size();
  summary.fk_failures = sigmas.size() - position.size();
  if (!position.empty()) {
    summary.position = ComputeStatistics(position);
    summary.orientation = ComputeStatistics(orientation);
  }
  return summary;
}

nlohmann::json PlanStatisticsJson(const ErrorStatistics& s) {
  return {{"mean", FiniteJson(s.mean)}, {"rms", FiniteJson(s.rms)}, {"max", FiniteJson(s.max)}};
}

nlohmann::json SummaryJson(const DesignSummary& s) {
  nlohmann::json out = {{"rows", s.rows}, {"source", s.source}, {"determined", s.determined}};
  if (!s.determined) {
    out["undetermined"] = s.undetermined;
    out["position_sigma_m"] = out["orientation_sigma_rad"] = nullptr;
    return out;
  }
  out["poses"] = s.poses;
  out["fk_failures"] = s.fk_failures;
  out["position_sigma_m"] = PlanStatisticsJson(s.position);
  out["orientation_sigma_rad"] = PlanStatisticsJson(s.orientation);
  out["d_criterion"] = FiniteJson(s.criterion);
  return out;
}

std::string FormatInputs(const std::vector<std::string>& ids,
                         const std::vector<Eigen::VectorXd>& inputs,
                         const std::vector<std::string>& comments) {
  std::string text;
  for (const std::string& c : comments) text += "# " + c + "\n";
  const Eigen::Index n = inputs.empty() ? 0 : inputs[0].size();
  text += "id";
  for (Eigen::Index k = 1; k <= n; ++k) text += fmt::format(",q{}", k);
  text += "\n";
  for (size_t i = 0; i < inputs.size(); ++i) {
    text += ids[i];
    for (Eigen::Index k = 0; k < n; ++k) text += fmt::format(",{}", inputs[i][k]);
    text += "\n";
  }
  return text;
}

}  // namespace

int RunPlanPoses(const MechanismRegistry& registry, const PlanPosesOptions& options) {
  if (!(options.sigma > 0.0)) throw UsageError("--sigma: must be > 0 (metres)");
  const std::vector<std::string> inputs =
      CommandInputs(registry, {options.model, options.candidates});
  CheckOutputs({options.out}, inputs);
  const LoadedModel model = LoadModel(registry, options.model);
  const Mechanism& mechanism = *model.mechanism;
  const int actuators = mechanism.num_actuators();

  // The candidates: the user's rows, or a dense grid over the range.
  std::vector<Eigen::VectorXd> candidates;
  std::vector<std::string> ids;
  std::string source;
  if (!options.candidates.empty()) {
    for (InputRow& row : ReadInputsCsv(options.candidates, actuators)) {
      candidates.push_back(std::move(row.inputs));
      ids.push_back(std::move(row.id));
    }
    source = fmt::format("the {} rows of {}", candidates.size(),
                         Printable(options.candidates, options.candidates.size()));
  } else {
    const double range =
        options.range >= 0.0 ? options.range : registry.Find(mechanism.name()).default_input_range;
    const int levels = options.levels > 0 ? options.levels : DefaultCandidateLevels(actuators);
    if (std::pow(levels, actuators) > 1e5) {
      throw UsageError(fmt::format("--levels {}: {} candidates is more than 1e5", levels,
                                   std::pow(levels, actuators)));
    }
    candidates = InputGrid(actuators, levels, range);
    for (size_t i = 0; i < candidates.size(); ++i) ids.push_back(fmt::format("c{}", i + 1));
    source = fmt::format("a grid of {} levels x {} inputs over +-{}", levels, actuators, range);
  }

  Progress progress("pkmcal plan-poses");
  progress.Update("screening candidates", 0, 1);
  const CandidateScreen screen = ScreenCandidates(mechanism, candidates);
  std::vector<Eigen::VectorXd> usable;
  for (const int i : screen.usable) usable.push_back(candidates[static_cast<size_t>(i)]);
  const std::string screened =
      fmt::format("{} unreachable, {} near singular", screen.unreachable, screen.near_singular);
  if (usable.empty()) {
    throw Error(fmt::format("plan-poses: none of {} is usable ({})", source, screened));
  }
  CalibrationOptions plan_options;
  plan_options.refine = !options.seed_only;
  const std::string plan_name = options.seed_only ? "staged steps" : "whole plan";
  progress.Update("linearising the plan", 0, 1);
  // The pose weights of the criterion at every usable candidate (the prediction's inputs).
  const std::vector<DesignPart> design = PlanDesign(mechanism, usable, plan_options, usable);
  std::string neediest;
  const int needed = RowsNeeded(design, &neediest);
  if (options.count < needed) {
    int parameters = 0, per_row = 0;
    for (const DesignPart& part : design) {
      if (part.label == neediest) parameters = part.parameters, per_row = part.residuals_per_row;
    }
    throw Error(fmt::format(
        "--count {}: the {} {} needs at least {} rows ({}: {} parameters, {} residuals per row)",
        options.count, mechanism.name(), plan_name, needed, neediest, parameters, per_row));
  }
  if (options.count > static_cast<int>(usable.size())) {
    throw Error(fmt::format("--count {}: only {} of {} are usable ({})", options.count,
                            usable.size(), source, screened));
  }

  RandomStream random(options.seed);
  SelectionOptions selection;
  selection.progress = [&](const std::string& phase, int done, int total) {
    progress.Update(phase, done, total);
  };
  std::vector<int> chosen = SelectPoseOptimal(design, options.count, random, selection);
  std::string undetermined;
  if (!DesignDetermines(design, chosen, &undetermined)) {
    throw Error(
        fmt::format("plan-poses: {} rows of {} do not determine {}: give more rows or more varied "
                    "candidates",
                    options.count, source, undetermined));
  }
  std::vector<int> all(usable.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  RandomStream grid_random(options.seed + 1);
  const std::vector<int> grid = RegularDesign(usable, all, options.count, grid_random);

  // The predicted accuracy of both, with each sub-problem's noise from a simulated
  // calibration on every usable candidate.
  progress.Update("estimating the noise", 0, 1);
  const std::vector<std::vector<double>> noise =
      PlanNoise(mechanism, usable, plan_options, options.sigma, options.seed);
  const auto predict = [&](const std::vector<int>& rows, const char* what) {
    DesignSummary summary;
    summary.determined = DesignDetermines(design, rows, &summary.undetermined);
    if (summary.determined) {
      progress.Update(what, 0, 1);
      std::vector<Eigen::VectorXd> at;
      for (const int i : rows) at.push_back(usable[static_cast<size_t>(i)]);
      summary = Summarise(PredictDesign(mechanism, at, plan_options, noise, usable));
      summary.determined = true;
      summary.criterion = DesignCriterion(design, rows);
    }
    summary.rows = static_cast<int>(rows.size());
    return summary;
  };
  DesignSummary chosen_summary = predict(chosen, "predicting the chosen set");
  // The regular grid is written instead where the prediction says it calibrates more
  // accurately (the 3-PRS seed plan: docs/pose-planning.md).
  DesignSummary grid_summary = predict(grid, "predicting the grid");
  grid_summary.source = "grid";
  if (grid_summary.determined && grid_summary.position.rms < chosen_summary.position.rms) {
    chosen = grid;
    chosen_summary = grid_summary;
  }
  progress.Clear();
  if (chosen_summary.poses == chosen_summary.fk_failures) {
    throw Error(
        "plan-poses: the predicted error could not be computed at any candidate "
        "(forward kinematics of the perturbed machines failed)");
  }

  std::vector<std::string> out_ids;
  std::vector<Eigen::VectorXd> out_inputs;
  for (const int i : chosen) {
    const int k = screen.usable[static_cast<size_t>(i)];
    out_ids.push_back(ids[static_cast<size_t>(k)]);
    out_inputs.push_back(candidates[static_cast<size_t>(k)]);
  }
  const std::vector<std::string> comments = {
      fmt::format("pkmcal plan-poses: {} rows for the {} {} of {}, chosen from {} ({}), "
                  "I-optimal from a D-optimal start, seed {}",
                  options.count, mechanism.name(), plan_name,
                  Printable(options.model, options.model.size()), source, screened, options.seed),
      fmt::format("{} set; predicted position sigma rms {:.4g} m over the {} usable candidates "
                  "(regular grid of the same size: {}), noise {} m per reflector coordinate",
                  chosen_summary.source, chosen_summary.position.rms, usable.size(),
                  grid_summary.determined ? fmt::format("{:.4g} m", grid_summary.position.rms)
                                          : std::string("does not determine the plan"),
                  options.sigma)};
  WriteFileAtomically(options.out, FormatInputs(out_ids, out_inputs, comments), inputs);

  if (options.json) {
    fmt::print("{}\n", OutputJson({{"chosen", SummaryJson(chosen_summary)},
                                   {"grid", SummaryJson(grid_summary)}},
                                  2));
    return 0;
  }
  fmt::print("chose {} rows for the {} {} from {} ({}); noise {} m per reflector coordinate\n",
             options.count, mechanism.name(), plan_name, source, screened, options.sigma);
  fmt::print("predicted error over the {} usable candidates:\n", usable.size());
  const auto line = [](const char* name, const DesignSummary& s) {
    if (!s.determined) {
      fmt::print("  {:<8} does not determine {}\n", name, s.undetermined);
      return;
    }
    fmt::print(
        "  {:<8} position sigma rms {:.3e} m (mean {:.3e}, max {:.3e})  orientation sigma rms "
        "{:.3e} rad (mean {:.3e}, max {:.3e})\n",
        name, s.position.rms, s.position.mean, s.position.max, s.orientation.rms,
        s.orientation.mean, s.orientation.max);
  };
  line("chosen", chosen_summary);
  line("grid", grid_summary);
  if (chosen_summary.source == "grid") {
    fmt::print(
        "the regular grid is predicted no less accurate than the planned set: it is "
        "the one written\n");
  }
  return 0;
}

}  // namespace pkmcal::app
