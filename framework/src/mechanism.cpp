#include "pkmcal/framework/mechanism.h"

#include <fmt/format.h>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal {

bool Mechanism::InWorkingAssemblyMode(const Eigen::VectorXd&, const Pose&) const { return true; }

std::vector<std::string> Mechanism::IndependentCoordinates() const {
  return {"x", "y", "z", "alpha", "beta", "gamma"};
}

Eigen::VectorXd Mechanism::IndependentCoordinatesOf(const Pose& pose) const {
  Eigen::VectorXd coordinates(6);
  coordinates << pose.position, EulerUVWFromRotation(pose.rotation);
  return coordinates;
}

std::optional<Pose> Mechanism::CompletePose(const Eigen::VectorXd& independent,
                                            std::string* why) const {
  if (independent.size() != 6) {
    if (why) *why = "expected the six coordinates x, y, z, alpha, beta, gamma";
    return std::nullopt;
  }
  Pose pose;
  pose.position = independent.head<3>();
  pose.rotation = RotationFromEulerUVW(independent.tail<3>());
  return pose;
}

std::unique_ptr<CalibrationPlan> Mechanism::MakeCalibrationPlan(
    std::shared_ptr<const MeasurementSet>, const CalibrationOptions&) const {
  throw Error(fmt::format("the {} declares no calibration plan", name()));
}

std::unique_ptr<Mechanism> Mechanism::WithParameters(const ParameterStore&) const {
  throw Error(fmt::format("the {} declares no calibration plan", name()));
}

std::unique_ptr<ParameterStore> Mechanism::Parameters() const {
  throw Error(fmt::format("the {} does not expose its parameters", name()));
}

Eigen::MatrixXd Mechanism::ClosureParameterJacobian(const Eigen::VectorXd&, const Pose&) const {
  throw Error(fmt::format("the {} does not provide its closure's parameter Jacobian", name()));
}

}  // namespace pkmcal
