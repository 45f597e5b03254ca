#include "report_covariance.h"

#include <fmt/format.h>

#include <cmath>

#include "pkmcal/framework/error.h"

namespace pkmcal::app {

ParameterCovariance CovarianceFromReport(const nlohmann::json& report, const std::string& path,
                                         const std::string& mechanism) {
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

}  // namespace pkmcal::app
