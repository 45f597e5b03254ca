#pragma once
// `pkmcal report` (docs/report.md): a calibrate report, the calibrated model and optionally the
// `validate --json --rows` outputs of the nominal and the calibrated model as one
// self-contained HTML page (XHTML syntax, inline SVG; no scripts, no external files).

#include <Eigen/Core>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "pkmcal/framework/mechanism.h"

namespace pkmcal::app {

struct ReportPage {
  std::string report_path, model_path;
  const nlohmann::json* report = nullptr;  ///< a checked calibrate report
  const Mechanism* model = nullptr;        ///< the calibrated model
  double input_range = 0.0;                ///< the mechanism's default input range (m or rad)
  const nlohmann::json* before = nullptr;  ///< validate --json --rows of the nominal model
  const nlohmann::json* after = nullptr;   ///< ... and of the calibrated one
};

/// The page.
std::string ReportHtml(const ReportPage& page);

/// The predicted position error (m) at an input vector, or nothing where it is unknown.
using PositionSigmaAt = std::function<std::optional<double>(const Eigen::VectorXd& inputs)>;

/// The position sigma of `model`'s forward kinematics propagated from `report`'s `covariance`
/// (predict's propagation, pose_uncertainty.h), or an empty function where the report's
/// covariance is malformed or does not name `model`'s parameters (the page then says so).
PositionSigmaAt PositionSigmaFromCovariance(const Mechanism& model, const nlohmann::json& report);

/// The map's SVG: `sigma_at` on a `levels` x `levels` grid of q1 and q2 over [-range, range]
/// with the other inputs at 0 (the middle of the simulated workspace).
std::string PredictedErrorMapSvg(const Mechanism& model, double range,
                                 const PositionSigmaAt& sigma_at, int levels = 15);

}  // namespace pkmcal::app
