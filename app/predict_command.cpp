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
  if (!report.is_object()) throw InputError(fmt::format("{}: not a calibrate report", path));
  if (report.contains("mechanism") && report["mechanism"].is_string() &&
      report["mechanism"].get<std::string>() != mechanism) {
    throw InputError(fmt::format("{}: the report is of a {} calibration, the model a {}", path,
                                 report["mechanism"].get<std::string>(), mechanism));
  }
  if (!report.contains("covariance")) {
    throw InputError(fmt::format(
        "{}: the report has no covariance (write it with this version's calibrate --report)",
        path));
  }
  const nlohmann::json& c = report["covariance"];
  if (!c.is_object() || !c.contains("parameters") || !c.contains("matrix") ||
      !c["parameters"].is_array() || !c["matrix"].is_array()) {
    throw InputError(fmt::format(
        "{}: covariance: expected {{\"parameters\": [names], \"matrix\": [[...]]}}", path));
  }
  ParameterCovariance covariance;
  for (const nlohmann::json& name : c["parameters"]) {
    if (!name.is_string())
      throw InputError(fmt::format("{}: covariance: a name is not a string", path));
    covariance.parameters.push_back(name.get<std::string>());
  }
  const size_t n = covariance.parameters.size();
  if (n == 0) throw InputError(fmt::format("{}: covariance: no parameters", path));
  if (c["matrix"].size() != n) {
    throw InputError(fmt::format("{}: covariance: {} parameters but {} matrix rows", path, n,
                                 c["matrix"].size()));
  }
  covariance.matrix.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  for (size_t i = 0; i < n; ++i) {
    const nlohmann::json& row = c["matrix"][i];
    if (!row.is_array() || row.size() != n) {
      throw InputError(
          fmt::format("{}: covariance: matrix row {} does not have {} entries", path, i + 1, n));
    }
    for (size_t j = 0; j < n; ++j) {
      if (!row[j].is_number() || !std::isfinite(row[j].get<double>())) {
        throw InputError(fmt::format("{}: covariance: matrix entry ({}, {}) is not a finite number",
                                     path, i + 1, j + 1));
      }
      covariance.matrix(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          row[j].get<double>();
    }
  }
  return covariance;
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
    sigmas = PredictPoseSigmas(*model.mechanism, covariance, inputs);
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
