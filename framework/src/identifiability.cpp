#include "pkmcal/framework/identifiability.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <memory>
#include <set>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/simulation.h"

namespace pkmcal {

int IdentifiabilityGridLevels(int num_actuators) {
  int levels = 6;
  while (levels > 3 && std::pow(levels, std::max(num_actuators, 1)) > 1000.0) --levels;
  return levels;
}

std::optional<std::string> StructuralDeficiency(const Mechanism& machine,
                                                const CalibrationOptions& options,
                                                const PlanRunOptions& run_options, double range) {
  const int n = machine.num_actuators();
  const std::vector<Eigen::VectorXd> grid = InputGrid(n, IdentifiabilityGridLevels(n), range);
  RandomStream random(1);  // no noise is drawn: the stream is unused
  const ReflectorLayout layout =
      CoincidentReflectorLayout(machine.PlatformRadius(), machine.BaseRadius());
  SimulationResult exact = SimulateMeasurements(machine, grid, layout, 0.0, random);
  if (exact.data.rows.size() * 2 < grid.size()) {
    throw Error(fmt::format(
        "identifiability probe: only {} of {} grid configurations over +-{:.3g} assemble",
        exact.data.rows.size(), grid.size(), range));
  }
  exact.data.source = "exact simulated data";
  auto data = std::make_shared<const MeasurementSet>(std::move(exact.data));
  const std::unique_ptr<CalibrationPlan> plan = machine.MakeCalibrationPlan(data, options);
  if (!plan) throw Error("identifiability probe: the mechanism declares no calibration plan");
  PlanRunOptions run;
  run.choices = run_options.choices;
  run.data = data;
  run.solver.max_iterations = 5;  // it starts at the solution
  try {
    (void)RunPlan(*plan, GaussNewtonOptimizer(), run);
  } catch (const DegenerateDataError& e) {
    // RunPlan's advice (more configurations) does not apply to exact data of a full grid.
    std::string what = e.what();
    const size_t advice = what.find(": more distinct configurations");
    if (advice != std::string::npos) what.resize(advice);
    return what;
  }
  return std::nullopt;
}

std::string ClassifyDegeneracy(const std::string& message, const Mechanism& start,
                               const CalibrationOptions& options, const PlanRunOptions& run_options,
                               double range) {
  if (!(range > 0.0) || !std::isfinite(range)) return message;
  try {
    const std::optional<std::string> structural =
        StructuralDeficiency(start, options, run_options, range);
    if (structural) {
      return fmt::format(
          "{} (structural: on exact data from a full grid of inputs over +-{:.3g} the plan is "
          "still degenerate, {}: these parameters never appear apart, so no data determine "
          "them; keep some fixed with --fix)",
          message, range, *structural);
    }
    return fmt::format(
        "{} (the data's: on exact data from a full grid of inputs over +-{:.3g} every "
        "sub-problem is determined)",
        message, range);
  } catch (const std::exception&) {
    return message;
  }
}

std::vector<std::string> BlocksNotIdentified(const CalibrationPlan& plan) {
  std::set<std::string> produced;
  for (const Stage& stage : plan.stages())
    produced.insert(stage.produces.begin(), stage.produces.end());
  std::vector<std::string> kept;
  for (const std::string& name : plan.initial().Names()) {
    if (!produced.count(name)) kept.push_back(name);
  }
  return kept;
}

}  // namespace pkmcal
