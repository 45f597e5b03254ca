#include "pkmcal/framework/pose_uncertainty.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/measurement.h"

namespace pkmcal {
namespace {

struct Coordinate {
  std::string block;
  int index = 0;  // 0-based tangent coordinate
};

// "limb1.n[2]" -> {"limb1.n", 1}; nothing if not of that form.
std::optional<Coordinate> ParseName(const std::string& name) {
  const size_t open = name.rfind('[');
  if (open == std::string::npos || name.size() < open + 3 || name.back() != ']') return {};
  int k = 0;
  for (size_t i = open + 1; i + 1 < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9' || k > 1000) return {};
    k = 10 * k + (name[i] - '0');
  }
  if (k < 1) return {};
  return Coordinate{name.substr(0, open), k - 1};
}

std::optional<std::string> FirstUnknown(const ParameterCovariance& covariance,
                                        const ParameterStore& blocks) {
  for (const std::string& name : covariance.parameters) {
    const std::optional<Coordinate> c = ParseName(name);
    if (!c || !blocks.Has(c->block) || c->index >= blocks.Get(c->block).manifold->TangentSize()) {
      return name;
    }
  }
  return {};
}

// Finite-difference step (m or rad) for dT/dtheta.
constexpr double kSensitivityStep = 1e-6;

}  // namespace

std::unique_ptr<ParameterStore> PlanBlocksOf(const Mechanism& mechanism, bool gains) {
  auto data = std::make_shared<MeasurementSet>();
  CalibrationOptions options;
  options.refine = true;
  options.gains = gains;
  const std::unique_ptr<CalibrationPlan> plan = mechanism.MakeCalibrationPlan(data, options);
  if (!plan) throw Error(fmt::format("the {} mechanism has no calibration plan", mechanism.name()));
  return CopyStore(plan->initial());
}

void CheckCovarianceNames(const ParameterCovariance& covariance, const ParameterStore& blocks) {
  if (const std::optional<std::string> unknown = FirstUnknown(covariance, blocks)) {
    throw Error(fmt::format("covariance parameter '{}' is not a parameter of the model", *unknown));
  }
}

std::vector<PoseSigma> PredictPoseSigmas(const Mechanism& calibrated, const ParameterStore& blocks,
                                         const ParameterCovariance& covariance,
                                         const std::vector<Eigen::VectorXd>& inputs,
                                         const PredictProgress& progress) {
  CheckCovarianceNames(covariance, blocks);
  const int n = static_cast<int>(covariance.parameters.size());
  const size_t rows = inputs.size();
  std::vector<PoseSigma> sigmas(rows);
  std::vector<Pose> poses(rows);
  for (size_t i = 0; i < rows; ++i) {
    const ForwardKinematicsResult fk = SolveForwardKinematics(calibrated, inputs[i]);
    sigmas[i].converged = fk.converged();
    poses[i] = fk.pose;
  }
  // D per row: 6 x n, [dp; dtheta] per parameter.
  std::vector<Eigen::MatrixXd> jacobians(rows, Eigen::MatrixXd::Zero(6, n));
  for (int j = 0; j < n; ++j) {
    const Coordinate c = *ParseName(covariance.parameters[static_cast<size_t>(j)]);
    std::unique_ptr<Mechanism> moved[2];
    for (int side = 0; side < 2; ++side) {
      std::unique_ptr<ParameterStore> store = CopyStore(blocks);
      ParameterBlock& block = store->Get(c.block);
      Eigen::VectorXd delta = Eigen::VectorXd::Zero(block.manifold->TangentSize());
      delta[c.index] = side == 0 ? kSensitivityStep : -kSensitivityStep;
      block.value = block.manifold->Plus(block.value, delta);
      moved[side] = calibrated.WithParameters(*store);
    }
    for (size_t i = 0; i < rows; ++i) {
      if (!sigmas[i].converged) continue;
      const ForwardKinematicsResult plus =
          SolveForwardKinematicsFrom(*moved[0], inputs[i], poses[i]);
      const ForwardKinematicsResult minus =
          SolveForwardKinematicsFrom(*moved[1], inputs[i], poses[i]);
      if (!plus.converged() || !minus.converged()) {
        sigmas[i].converged = false;
        continue;
      }
      jacobians[i].col(j) = PoseDifference(minus.pose, plus.pose) / (2 * kSensitivityStep);
    }
    if (progress) progress(j + 1, n);
  }
  for (size_t i = 0; i < rows; ++i) {
    if (!sigmas[i].converged) continue;
    const Eigen::MatrixXd pose_covariance =
        jacobians[i] * covariance.matrix * jacobians[i].transpose();
    sigmas[i].position_m = std::sqrt(std::max(0.0, pose_covariance.topLeftCorner(3, 3).trace()));
    sigmas[i].orientation_rad =
        std::sqrt(std::max(0.0, pose_covariance.bottomRightCorner(3, 3).trace()));
  }
  return sigmas;
}

std::vector<PoseSigma> PredictPoseSigmas(const Mechanism& calibrated,
                                         const ParameterCovariance& covariance,
                                         const std::vector<Eigen::VectorXd>& inputs,
                                         const PredictProgress& progress) {
  std::unique_ptr<ParameterStore> blocks = PlanBlocksOf(calibrated, false);
  if (FirstUnknown(covariance, *blocks)) {
    std::unique_ptr<ParameterStore> with_gains = PlanBlocksOf(calibrated, true);
    if (!FirstUnknown(covariance, *with_gains)) blocks = std::move(with_gains);
  }
  return PredictPoseSigmas(calibrated, *blocks, covariance, inputs, progress);
}

}  // namespace pkmcal
