#pragma once
// Reading a measurement file in a command: as ReadMeasurementCsv reads it, with a progress
// line on stderr while a large file is read (app/progress.h: only when stderr is a terminal).

#include <cstdint>
#include <cstdio>
#include <string>

#include "pkmcal/framework/measurement.h"

namespace pkmcal::app {

/// Files smaller than this (8 MiB, ~80 000 pose-form rows, well under a second) show no
/// progress: they are read before a person would notice.
inline constexpr std::uint64_t kReadProgressMinBytes = std::uint64_t{8} << 20;

/// ReadMeasurementCsv(path, num_actuators), the same result and errors; while it reads a
/// regular file of at least `min_bytes`, "reading PATH: MiB done/total" is redrawn on `stream`
/// when it is a terminal (or always with `force`, for tests), and erased at the end.
MeasurementSet ReadMeasurementsShowingProgress(const std::string& path, int num_actuators,
                                               std::FILE* stream = stderr, bool force = false,
                                               std::uint64_t min_bytes = kReadProgressMinBytes);

}  // namespace pkmcal::app
