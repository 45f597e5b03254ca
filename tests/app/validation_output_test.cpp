#include "../../app/validation_output.h"

#include <catch2/catch.hpp>
#include <cstdio>
#include <string>

using namespace pkmcal;
using namespace pkmcal::app;

namespace {

// What WriteValidationJson writes, read back from a temporary file.
std::string Written(const ValidationReport& report, bool rows) {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  WriteValidationJson(report, rows, file);
  std::rewind(file);
  std::string text;
  char buffer[4096];
  for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, file)) > 0;) text.append(buffer, n);
  std::fclose(file);
  return text;
}

// The whole object dumped at once, as `validate --json` printed it before streaming.
std::string Whole(const ValidationReport& report, bool rows) {
  return ValidationJson(report, rows)
             .dump(2, ' ', false, nlohmann::json::error_handler_t::replace) +
         "\n";
}

}  // namespace

TEST_CASE("validate --json written row by row: the same bytes as the whole object",
          "[validation_output]") {
  ValidationReport report;
  SECTION("no row") {}
  SECTION("rows, converged and not, odd ids") {
    for (int k = 0; k < 4; ++k) {
      RowValidation row;
      row.id = k == 2 ? "r\"2\"\n\xC3\xA9\xFF" : "row" + std::to_string(k);  // escapes, bad UTF-8
      row.line = k + 2;
      row.converged = k != 1;
      if (!row.converged) row.failure = "singular Jacobian";
      row.error.position_m = 1e-5 * (k + 1) / 3.0;
      row.error.orientation_rad = 2e-4 / (k + 1);
      row.error.euler_rad = 0.1 + k;
      report.rows.push_back(row);
    }
    report.poses = 4;
    report.fk_failures = 1;
    report.position = ErrorStatistics{1e-5, 2e-5, 3e-5};
    report.orientation = ErrorStatistics{1.0 / 3.0, 0.5, 0.75};
    report.euler = ErrorStatistics{0.0, -0.0, 1e300};
  }
  CHECK(Written(report, true) == Whole(report, true));
  CHECK(Written(report, false) == Whole(report, false));
}
