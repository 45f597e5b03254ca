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
#include "pkmcal/framework/residual_noise.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "pkmcal/mechanisms/rps3/rps3_mechanism.h"
#include "pkmcal/mechanisms/ups6/ups6_mechanism.h"
#include "support/test_machines.h"

using namespace pkmcal;

namespace {

struct MonteCarlo {
  double predicted_position_rms = 0, actual_position_rms = 0;
  double predicted_orientation_rms = 0, actual_orientation_rms = 0;
  // The sampling spread of the ratios predicted / actual: the relative standard error of the
  // Monte Carlo's RMS, from the spread of the draws' mean squared errors (the held-out rows
  // of one draw share its parameter error, so the draws are the independent samples):
  // se(RMS) / RMS = se(mean) / (2 mean).
  double position_ratio_se = 0, orientation_ratio_se = 0;
};

// The relative standard error of sqrt(mean(x)) over independent draws x.
double RmsRelativeError(const std::vector<double>& x) {
  double mean = 0, square = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  for (double v : x) square += (v - mean) * (v - mean);
  const double sd = std::sqrt(square / static_cast<double>(x.size() - 1));
  return sd / std::sqrt(static_cast<double>(x.size())) / (2.0 * mean);
}

// Pose-form data (no reflector points): each measured pose moved by independent Gaussian
// noise of `sigma` (m) per position coordinate and `sigma_rad` per rotation axis (RetractPose's
// tangent); `declared`: the calibration is told both levels (`calibrate --sigma --sigma-rad`).
struct PoseFormData {
  double sigma = 0, sigma_rad = 0;
  bool declared = false;
  /// Instead: the poses fitted to reflectors with `noise` per coordinate (the simulation's
  /// pose-form output), the points dropped; `sigma`, `sigma_rad` declared if `declared`.
  bool fitted_to_reflectors = false;
};

// `draws` noisy measurements of `truth` (reflectors at its joint frames, so the data are in its
// frames) at the even grid cells, calibrated from `nominal`; errors at every `stride`-th odd
// cell.
MonteCarlo Run(const Mechanism& nominal, const Mechanism& truth, int levels, double range,
               double noise, int draws, bool refine, int stride = 1,
               const PoseFormData* pose_form = nullptr) {
  const std::vector<Eigen::VectorXd> grid = InputGrid(truth.num_actuators(), levels, range);
  std::vector<Eigen::VectorXd> identify, held_out;
  int odd = 0;
  for (size_t i = 0; i < grid.size(); ++i) {
    if (IsEvenGridCell(static_cast<int>(i), truth.num_actuators(), levels)) {
      identify.push_back(grid[i]);
    } else if (odd++ % stride == 0) {
      held_out.push_back(grid[i]);
    }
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
  if (pose_form && pose_form->declared) {
    run_options.pose_form_noise.sigma = pose_form->sigma;
    run_options.pose_form_noise.sigma_rad = pose_form->sigma_rad;
  }
  double predicted_p = 0, actual_p = 0, predicted_o = 0, actual_o = 0;
  int count = 0;
  std::vector<double> draw_p, draw_o;  // each draw's mean squared error
  for (int draw = 1; draw <= draws; ++draw) {
    double p = 0, o = 0;
    RandomStream random(static_cast<std::uint64_t>(1000 + draw));
    auto data = std::make_shared<MeasurementSet>(
        SimulateMeasurements(truth, identify, layout,
                             pose_form && !pose_form->fitted_to_reflectors ? 0.0 : noise, random)
            .data);
    if (pose_form && pose_form->fitted_to_reflectors) {
      data->form = MeasurementForm::kPose;
      for (Measurement& row : data->rows) row.points.reset();
    } else if (pose_form) {
      data->form = MeasurementForm::kPose;
      for (Measurement& row : data->rows) {
        row.points.reset();
        Vector6d delta;
        for (int k = 0; k < 3; ++k) delta[k] = random.Gaussian(pose_form->sigma);
        for (int k = 3; k < 6; ++k) delta[k] = random.Gaussian(pose_form->sigma_rad);
        row.pose = RetractPose(row.pose, delta);
      }
    }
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
      p += (fk.pose.position - true_poses[i].position).squaredNorm();
      const double angle = RotationAngleBetween(fk.pose.rotation, true_poses[i].rotation);
      o += angle * angle;
      predicted_p += sigmas[i].position_m * sigmas[i].position_m;
      predicted_o += sigmas[i].orientation_rad * sigmas[i].orientation_rad;
      ++count;
    }
    actual_p += p;
    actual_o += o;
    draw_p.push_back(p / static_cast<double>(held_out.size()));
    draw_o.push_back(o / static_cast<double>(held_out.size()));
  }
  MonteCarlo result;
  result.position_ratio_se = RmsRelativeError(draw_p);
  result.orientation_ratio_se = RmsRelativeError(draw_o);
  result.predicted_position_rms = std::sqrt(predicted_p / count);
  result.actual_position_rms = std::sqrt(actual_p / count);
  result.predicted_orientation_rms = std::sqrt(predicted_o / count);
  result.actual_orientation_rms = std::sqrt(actual_o / count);
  return result;
}

// Position and orientation within +-30 % (issue #12's requirement). The Monte Carlo's own
// sampling error of the ratio is checked to be small enough for that band to mean something:
// 3 standard errors inside it (a right prediction fails by chance less than 0.3 % of the time).
void CheckAgainstMonteCarlo(const MonteCarlo& mc) {
  const double position_ratio = mc.predicted_position_rms / mc.actual_position_rms;
  const double orientation_ratio = mc.predicted_orientation_rms / mc.actual_orientation_rms;
  CAPTURE(mc.predicted_position_rms, mc.actual_position_rms, position_ratio);
  CAPTURE(mc.predicted_orientation_rms, mc.actual_orientation_rms, orientation_ratio);
  CAPTURE(mc.position_ratio_se, mc.orientation_ratio_se);
  WARN("position predicted/actual " << position_ratio << " (se " << mc.position_ratio_se
                                    << "), orientation " << orientation_ratio << " (se "
                                    << mc.orientation_ratio_se << ")");
  CHECK(3.0 * mc.position_ratio_se < 0.3);
  CHECK(3.0 * mc.orientation_ratio_se < 0.3);
  CHECK(position_ratio > 0.7);
  CHECK(position_ratio < 1.3);
  CHECK(orientation_ratio > 0.7);
  CHECK(orientation_ratio < 1.3);
}

}  // namespace

TEST_CASE("Predicted pose error matches a 40-draw Monte Carlo, 3-PRS whole plan", "[uncertainty]") {
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(testing::NominalDesign()));
  const prs3::Prs3Mechanism truth(testing::PerturbedGeometry());
  CheckAgainstMonteCarlo(Run(nominal, truth, 6, 0.075, 1e-5, 40, true));
}

TEST_CASE("Predicted pose error matches a 40-draw Monte Carlo, 3-PRS seed plan (inherited planes)",
          "[uncertainty]") {
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(testing::NominalDesign()));
  const prs3::Prs3Mechanism truth(testing::PerturbedGeometry());
  CheckAgainstMonteCarlo(Run(nominal, truth, 6, 0.075, 1e-5, 40, false));
}

// Pose-form rows: the shared sources of each row's pose noise, diag(sigma, sigma_rad) per
// coordinate. Noise in the assumed ratio sigma_rad = sigma / platform radius, its scale
// estimated from the residuals; and a ratio 3x that, declared.
TEST_CASE("Predicted pose error matches a 40-draw Monte Carlo, 3-PRS pose-form data",
          "[uncertainty]") {
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(testing::NominalDesign()));
  const prs3::Prs3Mechanism truth(testing::PerturbedGeometry());
  const double sigma = 1e-5;
  const PoseFormData estimated{sigma, sigma / truth.PlatformRadius(), false};
  const PoseFormData declared{sigma, 3.0 * sigma / truth.PlatformRadius(), true};
  for (bool refine : {true, false}) {
    CAPTURE(refine);
    CheckAgainstMonteCarlo(Run(nominal, truth, 6, 0.075, sigma, 40, refine, 1, &estimated));
    CheckAgainstMonteCarlo(Run(nominal, truth, 6, 0.075, sigma, 40, refine, 1, &declared));
  }
}

// Poses fitted to reflectors: their noise is correlated between position and orientation,
// which the pose-form model does not have; with its per-coordinate levels declared (from the
// reflector noise through MeasuredPoseCovariance, averaged over the rows) the prediction is
// still within the band.
TEST_CASE("Predicted pose error matches a 40-draw Monte Carlo, 3-PRS poses fitted to reflectors",
          "[uncertainty]") {
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(testing::NominalDesign()));
  const prs3::Prs3Mechanism truth(testing::PerturbedGeometry());
  const double sigma = 1e-5;
  RandomStream random(1);
  const MeasurementSet exact =
      SimulateMeasurements(truth, InputGrid(3, 6, 0.075),
                           CoincidentReflectorLayout(truth.PlatformRadius(), truth.BaseRadius()),
                           0.0, random)
          .data;
  double position = 0, orientation = 0;
  for (const Measurement& row : exact.rows) {
    const PoseCovariance c =
        MeasuredPoseCovariance(row, MeasurementForm::kPoints, TrackerNoise{sigma, 0.0});
    position += c.topLeftCorner<3, 3>().trace() / 3.0;
    orientation += c.bottomRightCorner<3, 3>().trace() / 3.0;
  }
  const double rows = static_cast<double>(exact.rows.size());
  const PoseFormData fitted{std::sqrt(position / rows), std::sqrt(orientation / rows), true, true};
  CAPTURE(fitted.sigma, fitted.sigma_rad);
  for (bool refine : {true, false}) {
    CAPTURE(refine);
    CheckAgainstMonteCarlo(Run(nominal, truth, 6, 0.075, sigma, 40, refine, 1, &fitted));
  }
}

TEST_CASE("Predicted pose error matches a 40-draw Monte Carlo, 3-RPS seed plan and whole plan",
          "[uncertainty]") {
  const rps3::Rps3Mechanism nominal(rps3::NominalGeometry(rps3::Rps3Design{}));
  RandomStream random(7);
  const rps3::Rps3Mechanism truth(
      rps3::PerturbGeometry(rps3::NominalGeometry(rps3::Rps3Design{}), 1e-3, random));
  for (bool refine : {false, true}) {
    CAPTURE(refine);
    CheckAgainstMonteCarlo(Run(nominal, truth, 4, rps3::kDefaultInputRange, 5e-6, 40, refine));
  }
}

TEST_CASE("Predicted pose error matches a 40-draw Monte Carlo, 6-UPS (six legs on shared poses)",
          "[uncertainty]") {
  const ups6::Ups6Mechanism nominal(ups6::NominalGeometry(ups6::Ups6Design{}));
  RandomStream random(11);
  const ups6::Ups6Mechanism truth(
      ups6::PerturbGeometry(ups6::NominalGeometry(ups6::Ups6Design{}), 1e-3, random));
  // 3^6 grid: 365 rows identify; every 8th of the 364 others is held out.
  CheckAgainstMonteCarlo(Run(nominal, truth, 3, ups6::kDefaultInputRange, 1e-5, 40, true, 8));
}

// The longer run of docs/uncertainty.md (hidden: `pkmcal_uncertainty_tests "[.uncertainty-long]"`).
TEST_CASE("Predicted pose error against a 200-draw Monte Carlo", "[.uncertainty-long]") {
  const prs3::Prs3Mechanism prs_nominal(prs3::NominalGeometry(testing::NominalDesign()));
  const prs3::Prs3Mechanism prs_truth(testing::PerturbedGeometry());
  const ups6::Ups6Mechanism ups_nominal(ups6::NominalGeometry(ups6::Ups6Design{}));
  RandomStream random(11);
  const ups6::Ups6Mechanism ups_truth(
      ups6::PerturbGeometry(ups6::NominalGeometry(ups6::Ups6Design{}), 1e-3, random));
  const PoseFormData pose_estimated{1e-5, 1e-5 / prs_truth.PlatformRadius(), false};
  const PoseFormData pose_declared{1e-5, 3e-5 / prs_truth.PlatformRadius(), true};
  for (bool refine : {true, false}) {
    CAPTURE(refine);
    CheckAgainstMonteCarlo(Run(prs_nominal, prs_truth, 6, 0.075, 1e-5, 200, refine));
    CheckAgainstMonteCarlo(
        Run(prs_nominal, prs_truth, 6, 0.075, 1e-5, 200, refine, 1, &pose_estimated));
    CheckAgainstMonteCarlo(
        Run(prs_nominal, prs_truth, 6, 0.075, 1e-5, 200, refine, 1, &pose_declared));
    CheckAgainstMonteCarlo(
        Run(ups_nominal, ups_truth, 3, ups6::kDefaultInputRange, 1e-5, 200, refine, 8));
  }
}
