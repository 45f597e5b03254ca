#include "validation_output.h"

#include <fmt/format.h>

namespace pkmcal::app {

nlohmann::json StatisticsJson(const std::optional<ErrorStatistics>& s) {
  if (!s) return nullptr;
  return {{"mean", s->mean}, {"rms", s->rms}, {"max", s->max}};
}

nlohmann::json ValidationJson(const ValidationReport& report, bool rows) {
  nlohmann::json out;
  out["poses"] = report.poses;
  out["fk_failures"] = report.fk_failures;
  out["position_error_m"] = StatisticsJson(report.position);
  out["orientation_error_rad"] = StatisticsJson(report.orientation);
  out["euler_error_rad"] = StatisticsJson(report.euler);
  if (rows) {
    nlohmann::json array = nlohmann::json::array();
    for (const RowValidation& row : report.rows) {
      nlohmann::json r = {{"id", row.id}, {"line", row.line}, {"converged", row.converged}};
      if (row.converged) {
        r["position_error_m"] = row.error.position_m;
        r["orientation_error_rad"] = row.error.orientation_rad;
        r["euler_error_rad"] = row.error.euler_rad;
      } else {
        r["position_error_m"] = nullptr;
        r["orientation_error_rad"] = nullptr;
        r["euler_error_rad"] = nullptr;
        r["failure"] = row.failure;
      }
      array.push_back(std::move(r));
    }
    out["rows"] = std::move(array);
  }
  return out;
}

void PrintValidationTable(const ValidationReport& report) {
  if (!report.position) return;
  fmt::print("{:<22}{:>14}{:>14}{:>14}\n", "error", "mean", "rms", "max");
  auto line = [](const char* name, const ErrorStatistics& s) {
    fmt::print("{:<22}{:>14.6e}{:>14.6e}{:>14.6e}\n", name, s.mean, s.rms, s.max);
  };
  line("position [m]", *report.position);
  line("orientation [rad]", *report.orientation);
  line("euler (Eq. 25) [rad]", *report.euler);
}

void PrintFkFailures(const ValidationReport& report, const std::string& data) {
  for (const RowValidation& row : report.rows) {
    if (!row.converged) fmt::print("  {}:{}: row {}: {}\n", data, row.line, row.id, row.failure);
  }
}

}  // namespace pkmcal::app
