// The predicted pose error (pose_uncertainty.h) against a Monte Carlo with known truth: one
// fixed true machine measured many times with fresh tracker noise, calibrated each time; the
// predicted RMS position error at held-out inputs, from the covariance the plan records
// (parameter_covariance.h), must match the RMS over draws of |p_calibrated - p_true| there.
#include "pkmcal/framework/pose_uncertainty.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <vector>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/random_stream.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "pkmcal/mechanisms/rps3/rps3_mechanism.h"
#include "support/test_machines.h"

using namespace pkmcal;

namespace {

struct MonteCarlo {
  double predicted_position_rms = 0, actual_position_rms = 0;
  double predicted_orientation_rms = 0, actual_orientation_rms = 0;
};

// `draws` noisy measurements of `truth` (reflectors at its joint frames, so the data are in its
// frames) at the even grid cells, calibrated from `nominal`; errors at the odd cells.
MonteCarlo Run(const Mechanism& nominal, const Mechanism& truth, int levels, double range,
               double noise, int draws, bool refine) {
  const std::vector<Eigen::VectorXd> grid = InputGrid(truth.num_actuators(), levels, range);
  std::vector<Eigen::VectorXd> identify, held_out;
  for (size_t i = 0; i < grid.size(); ++i) {
    (IsEvenGridCell(static_cast<int>(i), truth.num_actuators(), levels) ? identify : held_out)
        .push_back(grid[i]);
  }
  std::vector<Pose> true_poses;
  for (const Eigen::VectorXd& q : held_out) {
    const ForwardKinematicsResult fk = SolveForwardKinematics(truth, q);
    REQUIRE(fk.converged());
    true_poses.push_back(fk.pose);
  }
  const ReflectorLayout layout =
      CoincidentReflectorLayout(truth.PlatformRadius(), truth.BaseRadius());
  CalibrationOptions options;
  options.refine = refine;
  PlanRunOptions run_options;
  run_options.covariance = true;
  double predicted_p = 0, actual_p = 0, predicted_o = 0, actual_o = 0;
  int count = 0;
  for (int draw = 1; draw <= draws; ++draw) {
    RandomStream random(static_cast<std::uint64_t>(1000 + draw));
    auto data = std::make_shared<MeasurementSet>(
        SimulateMeasurements(truth, identify, layout, noise, random).data);
    const Calibration calibration =
        Calibrate(nominal, data, GaussNewtonOptimizer(), options, run_options);
    const ParameterCovariance& covariance = calibration.result.covariance;
    REQUIRE_FALSE(covariance.empty());
    const std::vector<PoseSigma> sigmas =
        PredictPoseSigmas(*calibration.identified, covariance, held_out);
    for (size_t i = 0; i < held_out.size(); ++i) {
      const ForwardKinematicsResult fk =
          SolveForwardKinematicsFrom(*calibration.identified, held_out[i], true_poses[i]);
      REQUIRE(fk.converged());
      REQUIRE(sigmas[i].converged);
      actual_p += (fk.pose.position - true_poses[i].position).squaredNorm();
      const double angle = RotationAngleBetween(fk.pose.rotation, true_poses[i].rotation);
      actual_o += angle * angle;
      predicted_p += sigmas[i].position_m * sigmas[i].position_m;
      predicted_o += sigmas[i].orientation_rad * sigmas[i].orientation_rad;
      ++count;
    }
  }
  MonteCarlo result;
  result.predicted_position_rms = std::sqrt(predicted_p / count);
  result.actual_position_rms = std::sqrt(actual_p / count);
  result.predicted_orientation_rms = std::sqrt(predicted_o / count);
  result.actual_orientation_rms = std::sqrt(actual_o / count);
  return result;
}

// Position within +-30 %. Orientation within +-30 % for the seed plan, and within -30 % /
// +50 % for the whole plan: its limb sub-problems share each row's measured pose, whose noise
// the covariance takes as independent between limbs, and so it overstates the orientation
// error by up to ~1.4 (docs/uncertainty.md).
void CheckAgainstMonteCarlo(const MonteCarlo& mc, bool whole_plan) {
  const double position_ratio = mc.predicted_position_rms / mc.actual_position_rms;
  const double orientation_ratio = mc.predicted_orientation_rms / mc.actual_orientation_rms;
  CAPTURE(mc.predicted_position_rms, mc.actual_position_rms, position_ratio);
  CAPTURE(mc.predicted_orientation_rms, mc.actual_orientation_rms, orientation_ratio);
  WARN("position predicted/actual " << position_ratio << ", orientation " << orientation_ratio);
  CHECK(position_ratio > 0.7);
  CHECK(position_ratio < 1.3);
  CHECK(orientation_ratio > 0.7);
  CHECK(orientation_ratio < (whole_plan ? 1.5 : 1.3));
}

}  // namespace

TEST_CASE("Predicted pose error matches a 40-draw Monte Carlo, 3-PRS whole plan", "[uncertainty]") {
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(testing::NominalDesign()));
  const prs3::Prs3Mechanism truth(testing::PerturbedGeometry());
  CheckAgainstMonteCarlo(Run(nominal, truth, 6, 0.075, 1e-5, 40, true), true);
}

TEST_CASE("Predicted pose error matches a 40-draw Monte Carlo, 3-PRS seed plan (inherited planes)",
          "[uncertainty]") {
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(testing::NominalDesign()));
  const prs3::Prs3Mechanism truth(testing::PerturbedGeometry());
  CheckAgainstMonteCarlo(Run(nominal, truth, 6, 0.075, 1e-5, 40, false), false);
}

TEST_CASE("Predicted pose error matches a 40-draw Monte Carlo, 3-RPS seed plan and whole plan",
          "[uncertainty]") {
  const rps3::Rps3Mechanism nominal(rps3::NominalGeometry(rps3::Rps3Design{}));
  RandomStream random(7);
  const rps3::Rps3Mechanism truth(
      rps3::PerturbGeometry(rps3::NominalGeometry(rps3::Rps3Design{}), 1e-3, random));
  for (bool refine : {false, true}) {
    CAPTURE(refine);
    CheckAgainstMonteCarlo(Run(nominal, truth, 4, rps3::kDefaultInputRange, 5e-6, 40, refine),
                           refine);
  }
}
