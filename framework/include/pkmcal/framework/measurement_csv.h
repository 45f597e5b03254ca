#pragma once
// The contract's measurement file (interface.md section 1): reading and writing.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pkmcal/framework/measurement.h"

namespace pkmcal {

/// Reads a measurement CSV for a mechanism with `num_actuators` inputs (columns q1..qN).
/// Every fault the contract lists throws InputError whose message starts "FILE:LINE:COL: "
/// and names the column: a missing, unknown or duplicated column, an empty, non-numeric or
/// non-finite value, a wrong number of fields, both pose forms or neither, a quaternion whose
/// norm is off 1 by more than 1e-3, a degenerate reflector triangle, no data rows.
MeasurementSet ReadMeasurementCsv(const std::string& path, int num_actuators);

/// Told, after each piece of a file is parsed (pieces of ~1 MiB that end at a line end), the
/// bytes parsed so far and the file's size in bytes (0 for a pipe, whose size is not known).
using ReadProgress = std::function<void(std::uint64_t bytes_parsed, std::uint64_t file_bytes)>;

/// The same, telling `progress` (if set) how far it has got: for a progress display on large
/// files. The result and every error are those of the overload above.
MeasurementSet ReadMeasurementCsv(const std::string& path, int num_actuators,
                                  const ReadProgress& progress);

/// The same, from text in memory; `source` names it in messages.
MeasurementSet ParseMeasurementCsv(const std::string& text, const std::string& source,
                                   int num_actuators);

/// Formats rows in the given form (points form needs every row's points), full precision
/// (the shortest text that reads back exactly), quaternions with qw >= 0. Each comment line is
/// written as "# ...".
std::string FormatMeasurementCsv(const MeasurementSet& set,
                                 const std::vector<std::string>& comments);

}  // namespace pkmcal
