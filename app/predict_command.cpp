// `pkmcal predict`: the calibrated model's predicted pose error at given inputs, from the
// parameter covariance of its `calibrate --report` (docs/uncertainty.md).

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
#include "pkmcal/framework/pose_uncertainty.h"
#include "progress.h"
#include "report_covariance.h"

namespace pkmcal::app {
namespace {

// The report's covariance; InputError "R.json: ..." when it has none or a malformed one.
ParameterCovariance ReadReportCovariance(const std::string& path, const std::string& mechanism) {
  const std::string text = ReadTextFile(path);
  nlohmann::json report;
  try {
    report = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(fmt::format("{}: not a JSON report (byte {})", path, e.byte));
  }
  return CovarianceFromReport(report, path, mechanism);
}

nlohmann::json StatisticsJson(const std::vector<double>& values) {
  const ErrorStatistics s = ComputeStatistics(values);
  return {{"mean", s.mean}, {"rms", s.rms}, {"max", s.max}};
}

}  // namespace

int RunPredict(const MechanismRegistry& registry, const PredictOptions& options) {
  const LoadedModel model = LoadModel(registry, options.model);
  const ParameterCovariance covariance =
      ReadReportCovariance(options.report, model.mechanism->name());
  const std::vector<InputRow> rows = ReadInputsCsv(options.data, model.mechanism->num_actuators());
  std::vector<Eigen::VectorXd> inputs;
  for (const InputRow& row : rows) inputs.push_back(row.inputs);
  std::vector<PoseSigma> sigmas;
  try {
    // On a terminal only: 2 n forward-kinematics solves per row take a while on many rows.
    Progress progress("pkmcal predict");
    sigmas = PredictPoseSigmas(*model.mechanism, covariance, inputs, [&](int done, int total) {
      progress.Update("parameters", done, total);
    });
    progress.Clear();
  } catch (const InputError&) {
    throw;
  } catch (const Error& e) {
    throw InputError(fmt::format("{}: {} ({})", options.report, e.what(), options.model));
  }
  std::vector<double> position, orientation;
  for (const PoseSigma& s : sigmas) {
    if (!s.converged) continue;
    position.push_back(s.position_m);
    orientation.push_back(s.orientation_rad);
  }
  if (position.empty()) {
    throw Error(fmt::format("{}: forward kinematics converged for none of the {} rows",
                            options.data, rows.size()));
  }
  if (options.json) {
    nlohmann::json out = {{"poses", rows.size()},
                          {"fk_failures", rows.size() - position.size()},
                          {"position_sigma_m", StatisticsJson(position)},
                          {"orientation_sigma_rad", StatisticsJson(orientation)}};
    if (options.rows) {
      nlohmann::json list = nlohmann::json::array();
      for (size_t i = 0; i < rows.size(); ++i) {
        const bool ok = sigmas[i].converged;
        list.push_back(
            {{"id", rows[i].id},
             {"position_sigma_m", ok ? FiniteJson(sigmas[i].position_m) : nullptr},
             {"orientation_sigma_rad", ok ? FiniteJson(sigmas[i].orientation_rad) : nullptr}});
      }
      out["rows"] = list;
    }
    fmt::print("{}\n", OutputJson(out, 2));
  } else {
    const ErrorStatistics p = ComputeStatistics(position), o = ComputeStatistics(orientation);
    fmt::print(
        "predicted error of {} ({}) at the {} poses of {} ({} forward-kinematics failures)\n",
        options.model, model.mechanism->name(), rows.size(), options.data,
        rows.size() - position.size());
    fmt::print("  position sigma    mean {:.3e} m    rms {:.3e} m    max {:.3e} m\n", p.mean, p.rms,
               p.max);
    fmt::print("  orientation sigma mean {:.3e} rad  rms {:.3e} rad  max {:.3e} rad\n", o.mean,
               o.rms, o.max);
  }
  return 0;
}

}  // namespace pkmcal::app
