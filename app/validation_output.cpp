#include "validation_output.h"

#include <fmt/format.h>

#include <string>

namespace pkmcal::app {

nlohmann::json StatisticsJson(const std::optional<ErrorStatistics>& s) {
  if (!s) return nullptr;
  return {{"mean", s->mean}, {"rms", s->rms}, {"max", s->max}};
}

namespace {

// As OutputJson (command_support.h) dumps: invalid UTF-8 replaced.
std::string Dump(const nlohmann::json& value) {
  return value.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

nlohmann::json RowJson(const RowValidation& row) {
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
  return r;
}

}  // namespace

nlohmann::json ValidationJson(const ValidationReport& report, bool rows) {
  nlohmann::json out;
  out["poses"] = report.poses;
  out["fk_failures"] = report.fk_failures;
  out["position_error_m"] = StatisticsJson(report.position);
  out["orientation_error_rad"] = StatisticsJson(report.orientation);
  out["euler_error_rad"] = StatisticsJson(report.euler);
  if (rows) {
    nlohmann::json array = nlohmann::json::array();
    for (const RowValidation& row : report.rows) array.push_back(RowJson(row));
    out["rows"] = std::move(array);
  }
  return out;
}

void WriteValidationJson(const ValidationReport& report, bool rows, std::FILE* out) {
  // The object without its rows, dumped as OutputJson would dump it whole; "rows" sorts last
  // of its keys, so the rows follow its other members: each row dumped on its own, indented
  // to its depth (4 spaces: a JSON text has no raw line ends inside its strings).
  std::string head = Dump(ValidationJson(report, false));
  if (!rows) {
    fmt::print(out, "{}\n", head);
    return;
  }
  head.resize(head.size() - 2);  // "\n}"
  if (report.rows.empty()) {
    fmt::print(out, "{},\n  \"rows\": []\n}}\n", head);
    return;
  }
  fmt::print(out, "{},\n  \"rows\": [\n", head);
  std::string text;
  for (size_t k = 0; k < report.rows.size(); ++k) {
    text.clear();
    const std::string row = Dump(RowJson(report.rows[k]));
    text.append("    ");
    for (const char c : row) {
      text.push_back(c);
      if (c == '\n') text.append("    ");
    }
    text.append(k + 1 < report.rows.size() ? ",\n" : "\n");
    std::fwrite(text.data(), 1, text.size(), out);
  }
  fmt::print(out, "  ]\n}}\n");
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
