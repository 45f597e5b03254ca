// The mechanisms declared by their limbs (mechanisms/limbs): the linear and the rotary delta
// against the contract's reference poses (an independent implementation), inverse kinematics
// against forward kinematics, the closure's and the swinging-sphere constraint's Jacobians
// against central differences, frames, and the staged calibration on noise-free simulated
// machines (known truth).
#include <catch2/catch.hpp>
#include <cmath>

#include "pkmcal/constraints/point_on_swinging_sphere.h"
#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/model_file.h"
#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/linear_delta/linear_delta.h"
#include "pkmcal/mechanisms/orthoglide/orthoglide.h"
#include "pkmcal/mechanisms/rotary_delta/rotary_delta.h"

using namespace pkmcal;
using limbs::SphereLimbMechanism;

namespace {

SphereLimbMechanism LinearDelta() {
  return SphereLimbMechanism(linear_delta::Declaration(),
                             linear_delta::NominalGeometry(linear_delta::LinearDeltaDesign{}));
}
SphereLimbMechanism RotaryDelta() {
  return SphereLimbMechanism(rotary_delta::Declaration(),
                             rotary_delta::NominalGeometry(rotary_delta::RotaryDeltaDesign{}));
}

struct Reference {
  Eigen::Vector3d q, p;
};

void CheckReferences(const Mechanism& machine, const std::vector<Reference>& references) {
  for (const Reference& r : references) {
    const ForwardKinematicsResult fk = SolveForwardKinematics(machine, r.q);
    REQUIRE(fk.converged());
    CHECK((fk.pose.position - r.p).lpNorm<Eigen::Infinity>() <= 1e-10);
    CHECK(RotationAngleBetween(fk.pose.rotation, Eigen::Matrix3d::Identity()) <= 1e-12);
  }
}

}  // namespace

TEST_CASE("linear-delta FK reproduces the contract's reference poses", "[delta]") {
  // Input 0: z = 0.6 - sqrt(0.3^2 - 0.15^2) = 0.340192378865 (closed form).
  CHECK(0.6 - std::sqrt(0.09 - 0.0225) == Approx(0.340192378865).margin(1e-12));
  CheckReferences(LinearDelta(),
                  {{{0, 0, 0}, {0, 0, 0.340192378865}},
                   {{0.03, -0.02, 0.01}, {-0.048629203076, 0.004281883364, 0.352315248623}}});
}

TEST_CASE("rotary-delta FK reproduces the contract's reference poses", "[delta]") {
  // Input 0: z = -sqrt(0.5^2 - 0.35^2) = -0.357071421427 (closed form).
  CHECK(-std::sqrt(0.25 - 0.1225) == Approx(-0.357071421427).margin(1e-12));
  CheckReferences(RotaryDelta(),
                  {{{0, 0, 0}, {0, 0, -0.357071421427}},
                   {{0.2, -0.1, 0.05}, {0.037051512822, 0.000655761731, -0.366030048283}}});
}

TEST_CASE("deltas: IK(FK(q)) = q on a grid, nominal and perturbed, in turned frames", "[delta]") {
  for (const SphereLimbMechanism& nominal : {LinearDelta(), RotaryDelta()}) {
    RandomStream random(5);
    const std::unique_ptr<Mechanism> perturbed = nominal.Perturbed(1e-3, random);
    Pose base, tool;
    base.rotation = ExpRotation(Eigen::Vector3d(0.3, -0.2, 0.5));
    base.position = {0.1, 0.2, -0.3};
    tool.rotation = ExpRotation(Eigen::Vector3d(-0.4, 0.1, 0.2));
    tool.position = {0.02, -0.01, 0.05};
    const std::unique_ptr<Mechanism> turned = perturbed->ReExpressed(base, tool);
    const double range = nominal.name() == "linear-delta" ? 0.05 : 0.3;
    for (const Mechanism* machine :
         std::vector<const Mechanism*>{&nominal, perturbed.get(), turned.get()}) {
      for (int i = -1; i <= 1; ++i) {
        for (int j = -1; j <= 1; ++j) {
          for (int k = -1; k <= 1; ++k) {
            const Eigen::Vector3d q(i * range, j * range * 0.7, k * range * 0.4);
            const ForwardKinematicsResult fk = SolveForwardKinematics(*machine, q);
            REQUIRE(fk.converged());
            const InverseKinematicsResult ik = machine->InverseKinematics(fk.pose);
            REQUIRE(ik.ok);
            CHECK((ik.inputs - q).lpNorm<Eigen::Infinity>() <= 1e-10);
          }
        }
      }
    }
    // The same machine in turned frames: poses transform as base^-1 T tool.
    const Eigen::Vector3d q(0.3 * range, -0.5 * range, 0.2 * range);
    const Pose a = SolveForwardKinematics(*perturbed, q).pose;
    const Pose b = SolveForwardKinematics(*turned, q).pose;
    const Pose expected = base.Inverse() * a * tool;
    CHECK((b.position - expected.position).norm() <= 1e-10);
    CHECK(RotationAngleBetween(b.rotation, expected.rotation) <= 1e-10);
  }
}

TEST_CASE("deltas: IK refuses a turned platform, saying by how much", "[delta]") {
  const SphereLimbMechanism machine = LinearDelta();
  Pose pose = SolveForwardKinematics(machine, Eigen::Vector3d::Zero()).pose;
  pose.rotation = ExpRotation(Eigen::Vector3d(0, 2e-6, 0)) * pose.rotation;
  const InverseKinematicsResult ik = machine.InverseKinematics(pose);
  CHECK_FALSE(ik.ok);
  CHECK(ik.failure.find("2e-06 rad") != std::string::npos);
}

TEST_CASE("deltas: closure Jacobians match central differences", "[delta]") {
  for (const SphereLimbMechanism& nominal : {LinearDelta(), RotaryDelta()}) {
    RandomStream random(9);
    const std::unique_ptr<Mechanism> machine = nominal.Perturbed(2e-3, random);
    const Eigen::Vector3d q(0.01, -0.02, 0.015);
    Pose pose = SolveForwardKinematics(*machine, q).pose;
    pose = RetractPose(pose, (Vector6d() << 1e-3, -2e-3, 1e-3, 0.02, -0.01, 0.03).finished());
    Matrix6d J_pose;
    Eigen::MatrixXd J_inputs;
    Vector6d c;
    machine->EvaluateClosure(q, pose, &c, {&J_pose, &J_inputs});
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Vector6d delta = Vector6d::Zero();
      delta[k] = h;
      Vector6d plus, minus;
      machine->EvaluateClosure(q, RetractPose(pose, delta), &plus);
      machine->EvaluateClosure(q, RetractPose(pose, -delta), &minus);
      CHECK(((plus - minus) / (2 * h) - J_pose.col(k)).lpNorm<Eigen::Infinity>() <= 1e-7);
    }
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d dq = Eigen::Vector3d::Zero();
      dq[k] = h;
      Vector6d plus, minus;
      machine->EvaluateClosure(q + dq, pose, &plus);
      machine->EvaluateClosure(q - dq, pose, &minus);
      CHECK(((plus - minus) / (2 * h) - J_inputs.col(k)).lpNorm<Eigen::Infinity>() <= 1e-7);
    }
  }
}

TEST_CASE("PointOnSwingingSphere: Jacobians and d r / d q match central differences",
          "[delta][constraints]") {
  std::vector<Pose> poses(2);
  poses[0].rotation = ExpRotation(Eigen::Vector3d(0.1, 0.2, -0.3));
  poses[0].position = {0.1, -0.05, -0.4};
  poses[1].position = {-0.02, 0.03, -0.35};
  const PointOnSwingingSphere constraint(poses, {0.3, -0.2}, true);
  std::vector<Eigen::VectorXd> values = {
      Eigen::Vector3d(0.05, 0.01, 0.02),           Eigen::Vector3d(0.2, -0.1, 0.01),
      Eigen::Vector3d(0.1, 0.9, 0.2).normalized(), Eigen::Vector3d(0.2, 0.03, -0.05),
      Eigen::VectorXd::Constant(1, 0.5),           Eigen::VectorXd::Constant(1, 1.1)};
  const std::vector<int> sizes = constraint.BlockSizes();
  REQUIRE(sizes.size() == values.size());
  auto evaluate = [&](std::vector<double*> jacobians) {
    std::vector<const double*> blocks;
    for (const Eigen::VectorXd& v : values) blocks.push_back(v.data());
    Eigen::Vector2d r;
    constraint.Evaluate(blocks.data(), r.data(), jacobians.empty() ? nullptr : jacobians.data());
    return r;
  };
  std::vector<Eigen::VectorXd> jacobians;
  std::vector<double*> pointers;
  for (int size : sizes) jacobians.push_back(Eigen::VectorXd::Zero(2 * size));
  for (Eigen::VectorXd& j : jacobians) pointers.push_back(j.data());
  evaluate(pointers);
  const double h = 1e-6;
  for (size_t b = 0; b < values.size(); ++b) {
    for (int i = 0; i < sizes[b]; ++i) {
      const double saved = values[b][i];
      values[b][i] = saved + h;
      const Eigen::Vector2d plus = evaluate({});
      values[b][i] = saved - h;
      const Eigen::Vector2d minus = evaluate({});
      values[b][i] = saved;
      for (int row = 0; row < 2; ++row) {
        CHECK((plus[row] - minus[row]) / (2 * h) ==
              Approx(jacobians[b][row * sizes[b] + i]).margin(1e-7));
      }
    }
  }
}

TEST_CASE("deltas: the staged plan recovers a perturbed machine from noise-free data", "[delta]") {
  for (const SphereLimbMechanism& nominal : {LinearDelta(), RotaryDelta()}) {
    ExperimentOptions options;
    options.levels = 4;
    options.range = nominal.name() == "linear-delta" ? linear_delta::kDefaultInputRange
                                                     : rotary_delta::kDefaultInputRange;
    options.perturb = 1e-3;
    options.noise_sigma = 0.0;
    options.seed = 3;
    const SimulatedExperiment experiment = SimulateExperiment(nominal, options);
    REQUIRE(experiment.skipped == 0);
    const Calibration calibration = Calibrate(
        nominal, std::make_shared<MeasurementSet>(experiment.identify), GaussNewtonOptimizer());
    REQUIRE(calibration.result.stages.size() == 2);
    CHECK(calibration.result.stages[0].name == "platform-orientation");
    CHECK(calibration.result.stages[1].parts.size() == 3);
    const ValidationReport report = ValidateModel(*calibration.identified, experiment.validate);
    CHECK(report.fk_failures == 0);
    CHECK(report.position->max <= 1e-9);
    CHECK(report.orientation->max <= 1e-9);
  }
}

TEST_CASE("orthoglide (declared from limbs only): closed-form poses, IK, calibration", "[delta]") {
  const SphereLimbMechanism machine(orthoglide::Declaration(),
                                    orthoglide::NominalGeometry(orthoglide::OrthoglideDesign{}));
  const double L = 0.30;
  // Input 0: the platform at the origin, every arm along its axis.
  CHECK(SolveForwardKinematics(machine, Eigen::Vector3d::Zero()).pose.position.norm() <= 1e-12);
  // Equal inputs t: by symmetry p = s (1, 1, 1) with (L - t + s)^2 + 2 s^2 = L^2.
  for (const double t : {0.04, -0.03}) {
    const double m = L - t;
    const double s = (-m + std::sqrt(m * m - 3.0 * (m * m - L * L))) / 3.0;
    const ForwardKinematicsResult fk =
        SolveForwardKinematics(machine, Eigen::Vector3d::Constant(t));
    REQUIRE(fk.converged());
    CHECK((fk.pose.position - Eigen::Vector3d::Constant(s)).norm() <= 1e-12);
    const InverseKinematicsResult ik = machine.InverseKinematics(fk.pose);
    REQUIRE(ik.ok);
    CHECK((ik.inputs - Eigen::Vector3d::Constant(t)).norm() <= 1e-12);
  }
  ExperimentOptions options;
  options.levels = 4;
  options.range = orthoglide::kDefaultInputRange;
  options.perturb = 1e-3;
  options.seed = 8;
  const SimulatedExperiment experiment = SimulateExperiment(machine, options);
  REQUIRE(experiment.skipped == 0);
  const Calibration calibration = Calibrate(
      machine, std::make_shared<MeasurementSet>(experiment.identify), GaussNewtonOptimizer());
  const ValidationReport report = ValidateModel(*calibration.identified, experiment.validate);
  CHECK(report.fk_failures == 0);
  CHECK(report.position->max <= 1e-9);
  CHECK(report.orientation->max <= 1e-9);
}
