#pragma once
// calibrate's fit options and verdict (docs/fit-verdict.md): --fix, --prior, --sigma,
// --sigma-rad, --sd-tolerance turned into the framework's terms, and the verdict as the
// report's `fit` object.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "pkmcal/framework/block_choices.h"
#include "pkmcal/framework/fit_verdict.h"
#include "pkmcal/framework/residual_noise.h"

namespace pkmcal::app {

/// A value of `option` that must be a finite number > 0; UsageError naming the option.
double PositiveOption(const std::string& option, const std::string& text);

/// --fix and --prior as BlockChoices; UsageError for a bad NAME=SIGMA.
BlockChoices ParseBlockChoices(const CalibrateOptions& options);

/// --sigma and --sigma-rad (nothing when --sigma is not given); UsageError for bad values.
std::optional<TrackerNoise> ParseTrackerNoise(const CalibrateOptions& options);

/// The report's `fit` object.
nlohmann::json FitJson(const FitVerdict& verdict, const CalibrationResult& result,
                       const std::optional<TrackerNoise>& noise);

}  // namespace pkmcal::app
