#pragma once
// The parameter covariance a `calibrate --report` file records (its `covariance` key), read
// for `predict` and for the predicted-error map of `report`.

#include <nlohmann/json.hpp>
#include <string>

#include "pkmcal/framework/parameter_covariance.h"

namespace pkmcal::app {

/// The covariance of the calibrate report `report` (read from `path`, named in messages) of a
/// `mechanism` calibration: InputError "PATH: ..." when the report is of another mechanism,
/// has no covariance, or a malformed one (names, matrix size, a non-finite entry).
ParameterCovariance CovarianceFromReport(const nlohmann::json& report, const std::string& path,
                                         const std::string& mechanism);

}  // namespace pkmcal::app
