#pragma once
// The `validate` command's outputs, shared with `calibrate --validate` and
// `calibrate --cross-validate`: the `validate --json` object and the readable table.

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "pkmcal/framework/pose_error.h"

namespace pkmcal::app {

/// {"mean", "rms", "max"}, or null when no row converged.
nlohmann::json StatisticsJson(const std::optional<ErrorStatistics>& statistics);

/// The `validate --json` object: poses, fk_failures and the three statistics; with `rows`
/// also "rows": one entry per data row in file order, null errors where FK failed.
nlohmann::json ValidationJson(const ValidationReport& report, bool rows);

/// The same object as OutputJson(ValidationJson(report, rows), 2) and a line end, the same
/// bytes, written to `out` row by row: a million rows need no million JSON nodes at once.
void WriteValidationJson(const ValidationReport& report, bool rows, std::FILE* out);

/// The readable table of `validate`: a header line and one line per error kind (nothing
/// when no row converged).
void PrintValidationTable(const ValidationReport& report);

/// One line per row whose forward kinematics failed, "  FILE:LINE: row ID: why".
void PrintFkFailures(const ValidationReport& report, const std::string& data);

}  // namespace pkmcal::app
