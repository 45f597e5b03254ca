#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "command_support.h"
#include "commands.h"
#include "measurement_input.h"
#include "pkmcal/framework/calibration_methods.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/optimizer_registry.h"
#include "pkmcal/framework/pose_error.h"
#include "progress.h"
#include "run_meter.h"

namespace pkmcal::app {
namespace {

nlohmann::json Number(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

struct Case {
  std::string method, optimizer;
};

// Every method with every optimizer named, or by default: the staged methods with every
// registered optimizer, the all-at-once ones with the two native least-squares solvers.
std::vector<Case> Cases(const OptimizerRegistry& optimizers, const BenchOptions& options) {
  const std::vector<std::string>& methods =
      options.methods.empty() ? CalibrationMethodNames() : options.methods;
  for (const std::string& method : methods) {
    const auto& valid = CalibrationMethodNames();
    if (std::find(valid.begin(), valid.end(), method) == valid.end()) {
      throw UsageError(
          fmt::format("--method: unknown method '{}' (valid: two-step, "
                      "two-step+refine, simultaneous, full-pose)",
                      method));
    }
  }
  for (const std::string& name : options.optimizers) optimizers.Create(name);  // validates
  std::vector<Case> cases;
  for (const std::string& method : methods) {
    std::vector<std::string> names = options.optimizers;
    if (names.empty()) {
      const bool staged = method == "two-step" || method == "two-step+refine";
      names = staged ? optimizers.Names()
                     : std::vector<std::string>{"gauss-newton", "levenberg-marquardt"};
    }
    for (const std::string& name : names) cases.push_back({method, name});
  }
  return cases;
}

template <typename T>
double Median(std::vector<T> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2
             ? static_cast<double>(values[n / 2])
             : 0.5 * (static_cast<double>(values[n / 2 - 1]) + static_cast<double>(values[n / 2]));
}

// The order of the cases in each round: shuffled anew per round from a fixed seed (Fisher-Yates
// on std::mt19937, whose output the standard fixes), so that no case always runs after the
// same neighbour or first in a round, and two runs of the benchmark time the same schedule.
class RoundOrder {
 public:
  explicit RoundOrder(size_t cases) : order_(cases) {
    std::iota(order_.begin(), order_.end(), size_t{0});
  }
  const std::vector<size_t>& Next() {
    for (size_t i = order_.size(); i > 1; --i) std::swap(order_[i - 1], order_[rng_() % i]);
    return order_;
  }

 private:
  std::vector<size_t> order_;
  std::mt19937 rng_{20261218};
};

}  // namespace

int RunBench(const MechanismRegistry& mechanisms, const OptimizerRegistry& optimizers,
             const BenchOptions& options) {
  if (options.repeat < 1) throw UsageError("--repeat: must be at least 1");
  const std::vector<Case> cases = Cases(optimizers, options);
  const LoadedModel model = LoadModel(mechanisms, options.model);
  const int actuators = model.mechanism->num_actuators();
  const auto identify =
      std::make_shared<MeasurementSet>(ReadMeasurementsShowingProgress(options.data, actuators));
  const MeasurementSet validate = ReadMeasurementsShowingProgress(options.validate, actuators);

  RunMeter meter;  // on this thread, which runs every calibration
  if (!options.json) {
    fmt::print("{} identify rows of {}, {} validate rows of {}, median of {} runs\n",
               identify->rows.size(), options.data, validate.rows.size(), options.validate,
               options.repeat);
    if (!meter.counts_instructions()) {
      fmt::print("instructions: not counted on this machine ({})\n", meter.why_no_instructions());
    }
    fmt::print("{:<16}{:<22}{:>12}{:>12}{:>14}{:>6}{:>7}{:>12}{:>12}{:>12}  {}\n", "method",
               "optimizer", "median [us]", "cpu [us]", "instructions", "iter", "evals", "rms [m]",
               "pos [m]", "rot [rad]", "status");
  }
  // Each case runs once untimed first (caches, page faults, lazy initialisation). The timed
  // runs are interleaved, round by round over the cases in an order shuffled per round, so
  // that a slow phase of a shared machine falls on every case alike and the ratios of the
  // medians stay meaningful.
  struct CaseRuns {
    std::unique_ptr<Optimizer> optimizer;
    std::vector<RunCost> costs;
    MethodResult result;
    std::string failure;
  };
  std::vector<CaseRuns> runs(cases.size());
  for (size_t k = 0; k < cases.size(); ++k)
    runs[k].optimizer = optimizers.Create(cases[k].optimizer);
  auto run_case = [&](size_t k) {
    CaseRuns& run = runs[k];
    try {
      run.result =
          RunCalibrationMethod(cases[k].method, *model.mechanism, identify, *run.optimizer);
    } catch (const UsageError&) {
      throw;
    } catch (const std::exception& e) {
      run.failure = e.what();  // reported in the row; the benchmark goes on
    }
  };
  for (size_t k = 0; k < cases.size(); ++k) {
    run_case(k);
    runs[k].failure.clear();  // a failure is timed (and reported) in the first round
  }
  RoundOrder order(cases.size());
  Progress progress("pkmcal bench");  // on a terminal only, drawn between the timed runs
  for (int round = 0; round < options.repeat; ++round) {
    progress.Update("round", round, options.repeat);
    for (const size_t k : order.Next()) {
      CaseRuns& run = runs[k];
      if (!run.failure.empty()) continue;
      meter.Start();
      run_case(k);
      run.costs.push_back(meter.Stop());
    }
  }
  progress.Clear();
  for (size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const std::unique_ptr<Optimizer>& optimizer = runs[k].optimizer;
    const std::vector<RunCost>& costs = runs[k].costs;
    const MethodResult& result = runs[k].result;
    const std::string& failure = runs[k].failure;
    nlohmann::json row = {{"method", c.method}, {"optimizer", optimizer->Name()}};
    std::vector<double> wall, cpu;
    std::vector<std::uint64_t> instructions;
    for (const RunCost& cost : costs) {
      wall.push_back(cost.wall_us);
      cpu.push_back(cost.cpu_us);
      if (cost.instructions) instructions.push_back(*cost.instructions);
    }
    const double median = Median(wall);
    row["median_us"] = median;
    row["median_cpu_us"] = Median(cpu);
    // Only where every run was counted (the key is left out on a machine without a counter).
    const bool counted = !costs.empty() && instructions.size() == costs.size();
    if (counted) row["median_instructions"] = Median(instructions);
    row["repeat"] = static_cast<int>(costs.size());
    row["iterations"] = result.iterations;
    row["evaluations"] = result.evaluations;
    row["status"] = failure.empty() ? result.status : "failed: " + failure;
    row["final_rms_m"] = failure.empty() ? Number(result.final_rms) : nlohmann::json(nullptr);
    ValidationReport report;
    if (failure.empty() && result.identified) report = ValidateModel(*result.identified, validate);
    row["position_error_mean_m"] = report.position ? Number(report.position->mean) : nullptr;
    row["position_error_max_m"] = report.position ? Number(report.position->max) : nullptr;
    row["orientation_error_mean_rad"] =
        report.orientation ? Number(report.orientation->mean) : nullptr;
    row["orientation_error_max_rad"] =
        report.orientation ? Number(report.orientation->max) : nullptr;
    row["fk_failures"] = report.fk_failures;
    row["identify_poses"] = identify->rows.size();
    row["validate_poses"] = validate.rows.size();
    if (options.json) {
      fmt::print("{}\n", OutputJson(row));
    } else {
      auto e = [](const nlohmann::json& v) {
        return v.is_number() ? fmt::format("{:.3e}", v.get<double>()) : std::string("-");
      };
      fmt::print("{:<16}{:<22}{:>12.1f}{:>12.1f}{:>14}{:>6}{:>7}{:>12}{:>12}{:>12}  {}\n", c.method,
                 optimizer->Name(), median, Median(cpu),
                 counted ? fmt::format("{:.0f}", Median(instructions)) : std::string("-"),
                 result.iterations, result.evaluations, e(row["final_rms_m"]),
                 e(row["position_error_mean_m"]), e(row["orientation_error_mean_rad"]),
                 row["status"].get<std::string>());
    }
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace pkmcal::app
