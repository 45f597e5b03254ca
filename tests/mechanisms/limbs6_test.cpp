// Six-limb mechanisms declared by their limbs (limbs/sphere_limbs.h, PlatformMotion::kFull):
// a 6-PUS (centres on lines), the built-in 6-RUS (centres on circles) and a 6-UPS declared by
// growing spheres, the last against the hand-written built-in 6-UPS (an independent
// implementation of the same machine). Closed-form home poses, closure and parameter
// Jacobians against central differences, IK(FK(q)) = q on a grid in turned frames, the
// identified schema read back, and the staged plan on noise-free simulated machines.
#include <catch2/catch.hpp>
#include <cmath>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/model_file.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/builtin_mechanisms.h"
#include "pkmcal/mechanisms/rus6/rus6.h"
#include "pkmcal/mechanisms/ups6/ups6_mechanism.h"

using namespace pkmcal;
using limbs::SphereLimbMechanism;

namespace {

// The zig-zag angles of the 6-UPS design (ups6_geometry.h), written again here.
double ZigZag(int k, double half_angle, bool platform) {
  const double sign = k % 2 == 0 ? -1.0 : 1.0, m = (k / 2) * 2.0 * M_PI / 3.0;
  return m + sign * (platform ? M_PI / 3.0 - half_angle : half_angle);
}
Eigen::Vector3d OnCircle(double radius, double angle) {
  return radius * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0);
}

// The out-of-tree example's 6-PUS: vertical rails at radius 0.5, joints at 0.3, links 0.5.
SphereLimbMechanism Pus6() {
  limbs::SphereLimbDeclaration declaration;
  declaration.name = "test-6-PUS";
  declaration.path = limbs::CentrePath::kLine;
  declaration.motion = limbs::PlatformMotion::kFull;
  declaration.platform_side = 1.0;
  declaration.chain = "leg";
  limbs::SphereLimbGeometry geometry;
  for (int k = 0; k < 6; ++k) {
    limbs::SphereLimb leg;
    leg.point = OnCircle(0.5, ZigZag(k, 0.2618, false));
    leg.e = OnCircle(0.3, ZigZag(k, 0.2618, true));
    leg.L = 0.5;
    geometry.limbs.push_back(leg);
  }
  return SphereLimbMechanism(declaration, geometry);
}

SphereLimbMechanism Rus6() {
  return SphereLimbMechanism(rus6::Declaration(), rus6::NominalGeometry(rus6::Rus6Design{}));
}

// The built-in 6-UPS's geometry declared as growing spheres: A = a, e = b, L = L.
SphereLimbMechanism Ups6ByLimbs(const ups6::Ups6Geometry& g) {
  limbs::SphereLimbDeclaration declaration;
  declaration.name = "test-6-UPS";
  declaration.path = limbs::CentrePath::kGrowing;
  declaration.motion = limbs::PlatformMotion::kFull;
  declaration.platform_side = 1.0;
  declaration.chain = "leg";
  limbs::SphereLimbGeometry geometry;
  for (const ups6::Ups6Leg& leg : g.legs) {
    limbs::SphereLimb limb;
    limb.point = leg.a;
    limb.e = leg.b;
    limb.L = leg.L;
    geometry.limbs.push_back(limb);
  }
  return SphereLimbMechanism(declaration, geometry);
}

double PoseDistance(const Pose& a, const Pose& b) {
  return std::max((a.position - b.position).norm(), RotationAngleBetween(a.rotation, b.rotation));
}

std::vector<SphereLimbMechanism> Machines() {
  return {Pus6(), Rus6(), Ups6ByLimbs(ups6::NominalGeometry(ups6::Ups6Design{}))};
}

double Range(const Mechanism& machine) {
  if (machine.name() == "6-RUS") return rus6::kDefaultInputRange;
  if (machine.name() == "test-6-UPS") return ups6::kDefaultInputRange;
  return 0.05;
}

}  // namespace

TEST_CASE("limbs6: home poses in closed form", "[limbs6]") {
  // 6-PUS and 6-RUS: R = I, p = (0, 0, h), h = sqrt(L^2 - gap^2), the gap between a centre at
  // radius r_c and its joint at radius 0.3, 60deg - 2 (0.2618) apart in angle.
  const double angle = M_PI / 3.0 - 2 * 0.2618;
  for (const SphereLimbMechanism& machine : {Pus6(), Rus6()}) {
    const double rc = 0.5;  // the rails; the 6-RUS's crank tips, 0.35 + 0.15
    const double h = std::sqrt(0.25 - (rc * rc + 0.09 - 2 * rc * 0.3 * std::cos(angle)));
    const ForwardKinematicsResult fk = SolveForwardKinematics(machine, Eigen::VectorXd::Zero(6));
    REQUIRE(fk.converged());
    CHECK((fk.pose.position - Eigen::Vector3d(0, 0, h)).norm() <= 1e-12);
    CHECK(RotationAngleBetween(fk.pose.rotation, Eigen::Matrix3d::Identity()) <= 1e-12);
    CHECK(machine.IndependentCoordinates() ==
          std::vector<std::string>{"x", "y", "z", "alpha", "beta", "gamma"});
  }
}

TEST_CASE("limbs6: growing spheres are the built-in 6-UPS, pose for pose and input for input",
          "[limbs6]") {
  for (const int seed : {0, 4}) {
    ups6::Ups6Geometry g = ups6::NominalGeometry(ups6::Ups6Design{});
    if (seed > 0) {
      RandomStream random(seed);
      g = ups6::PerturbGeometry(g, 1e-3, random);
    }
    const ups6::Ups6Mechanism built_in(g);
    const SphereLimbMechanism declared = Ups6ByLimbs(g);
    for (const Eigen::VectorXd& q : InputGrid(6, 2, ups6::kDefaultInputRange)) {
      const ForwardKinematicsResult a = SolveForwardKinematics(built_in, q);
      const ForwardKinematicsResult b = SolveForwardKinematics(declared, q);
      REQUIRE(a.converged());
      REQUIRE(b.converged());
      CHECK(PoseDistance(a.pose, b.pose) <= 1e-12);
      const InverseKinematicsResult ik = declared.InverseKinematics(a.pose);
      REQUIRE(ik.ok);
      CHECK((ik.inputs - built_in.InverseKinematics(a.pose).inputs).lpNorm<Eigen::Infinity>() <=
            1e-12);
    }
  }
}

TEST_CASE("limbs6: closure and parameter Jacobians match central differences", "[limbs6]") {
  for (const SphereLimbMechanism& nominal : Machines()) {
    CAPTURE(nominal.name());
    RandomStream random(9);
    const std::unique_ptr<Mechanism> machine = nominal.Perturbed(2e-3, random);
    const double range = Range(nominal);
    Eigen::VectorXd q(6);
    q << 0.3, -0.5, 0.2, 0.6, -0.1, 0.4;
    q *= range;
    const ForwardKinematicsResult fk = SolveForwardKinematics(*machine, q);
    REQUIRE(fk.converged());
    const Pose pose =
        RetractPose(fk.pose, (Vector6d() << 1e-3, -2e-3, 1e-3, 0.02, -0.01, 0.03).finished());
    Matrix6d J_pose;
    Eigen::MatrixXd J_inputs;
    Vector6d c;
    machine->EvaluateClosure(q, pose, &c, {&J_pose, &J_inputs});
    CHECK(c.norm() > 1e-4);  // off the assembled pose
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Vector6d delta = Vector6d::Zero();
      delta[k] = h;
      Vector6d plus, minus;
      machine->EvaluateClosure(q, RetractPose(pose, delta), &plus);
      machine->EvaluateClosure(q, RetractPose(pose, -delta), &minus);
      CHECK(((plus - minus) / (2 * h) - J_pose.col(k)).lpNorm<Eigen::Infinity>() <= 1e-7);
      Eigen::VectorXd dq = Eigen::VectorXd::Zero(6);
      dq[k] = h;
      machine->EvaluateClosure(q + dq, pose, &plus);
      machine->EvaluateClosure(q - dq, pose, &minus);
      CHECK(((plus - minus) / (2 * h) - J_inputs.col(k)).lpNorm<Eigen::Infinity>() <= 1e-7);
    }
    // Every ambient coordinate of every block (unit vectors too: the closure is defined off
    // the sphere), against WithParameters of the moved store.
    const std::unique_ptr<ParameterStore> parameters = machine->Parameters();
    const Eigen::MatrixXd J_theta = machine->ClosureParameterJacobian(q, pose);
    int column = 0;
    for (const std::string& name : parameters->Names()) {
      const int size = static_cast<int>(parameters->Get(name).value.size());
      for (int i = 0; i < size; ++i) {
        CAPTURE(name, i);
        auto closure_at = [&](double step) {
          const std::unique_ptr<ParameterStore> moved = CopyStore(*parameters);
          moved->Get(name).value[i] += step;
          Vector6d value;
          machine->WithParameters(*moved)->EvaluateClosure(q, pose, &value);
          return value;
        };
        CHECK(((closure_at(h) - closure_at(-h)) / (2 * h) - J_theta.col(column + i))
                  .lpNorm<Eigen::Infinity>() <= 1e-7);
      }
      column += size;
    }
    CHECK(column == J_theta.cols());
  }
}

TEST_CASE("limbs6: IK(FK(q)) = q on a grid, nominal, perturbed and in turned frames", "[limbs6]") {
  for (const SphereLimbMechanism& nominal : Machines()) {
    CAPTURE(nominal.name());
    RandomStream random(5);
    const std::unique_ptr<Mechanism> perturbed = nominal.Perturbed(1e-3, random);
    Pose base, tool;
    base.rotation = ExpRotation(Eigen::Vector3d(0.3, -0.2, 0.5));
    base.position = {0.1, 0.2, -0.3};
    tool.rotation = ExpRotation(Eigen::Vector3d(-0.4, 0.1, 0.2));
    tool.position = {0.02, -0.01, 0.05};
    const std::unique_ptr<Mechanism> turned = perturbed->ReExpressed(base, tool);
    const double range = Range(nominal);
    for (const Mechanism* machine :
         std::vector<const Mechanism*>{&nominal, perturbed.get(), turned.get()}) {
      double worst = 0.0;
      for (const Eigen::VectorXd& q : InputGrid(6, 3, range)) {
        const ForwardKinematicsResult fk = SolveForwardKinematics(*machine, q);
        REQUIRE(fk.converged());
        CHECK(machine->InWorkingAssemblyMode(q, fk.pose));
        const InverseKinematicsResult ik = machine->InverseKinematics(fk.pose);
        REQUIRE(ik.ok);
        worst = std::max(worst, (ik.inputs - q).lpNorm<Eigen::Infinity>());
        // The independent coordinates complete to the pose.
        std::string why;
        const std::optional<Pose> complete =
            machine->CompletePose(machine->IndependentCoordinatesOf(fk.pose), &why);
        REQUIRE(complete);
        CHECK(PoseDistance(*complete, fk.pose) <= 1e-12);
      }
      CHECK(worst <= 1e-10);
    }
    Eigen::VectorXd q(6);
    q << 0.3, -0.5, 0.2, 0.1, 0.0, -0.6;
    q *= range;
    const Pose a = SolveForwardKinematics(*perturbed, q).pose;
    const Pose b = SolveForwardKinematics(*turned, q).pose;
    CHECK(PoseDistance(b, base.Inverse() * a * tool) <= 1e-10);
  }
}

TEST_CASE("limbs6: the identified schema is {legs: [...]} without a platform rotation, read back",
          "[limbs6]") {
  const SphereLimbMechanism nominal = Pus6();
  RandomStream random(2);
  const std::unique_ptr<Mechanism> machine = nominal.Perturbed(1e-3, random);
  ModelWriter identified;
  machine->WriteIdentified(identified);
  const ModelFile file =
      ModelFile::Create("test-6-PUS", ModelWriter()).WithIdentified(std::move(identified));
  const std::string text = file.Format();
  CHECK(text.find("\"legs\"") != std::string::npos);
  CHECK(text.find("platform_rotation") == std::string::npos);
  const ModelFile parsed = ModelFile::Parse(text, "m.json");
  const SphereLimbMechanism read(
      nominal.declaration(),
      limbs::ReadSphereLimbGeometry(nominal.declaration(), *parsed.identified(), false));
  for (const Eigen::VectorXd& q : InputGrid(6, 2, 0.05)) {
    CHECK(PoseDistance(SolveForwardKinematics(read, q).pose,
                       SolveForwardKinematics(*machine, q).pose) <= 1e-12);
  }
  // The 6-RUS through the registry: its keys are a circle's.
  MechanismRegistry registry;
  RegisterBuiltinMechanisms(registry);
  ModelWriter design, written;
  registry.Find("6-RUS").write_default_nominal(design);
  Rus6().WriteIdentified(written);
  const std::string rus =
      ModelFile::Create("6-RUS", std::move(design)).WithIdentified(std::move(written)).Format();
  for (const char* key :
       {"\"limbs\"", "\"axis\"", "\"c\"", "\"base_half_angle\"", "\"rod_length\""}) {
    CHECK(rus.find(key) != std::string::npos);
  }
  // A design whose rods cannot reach the platform (the tips 0.5 m out, the joints 0.3 m: at
  // least 0.28 m apart) is refused, naming the key.
  const std::string short_rods =
      R"({"mechanism": "6-RUS", "nominal": {"base_radius": 0.35, "base_half_angle": 0.2618, )"
      R"("crank_length": 0.15, "platform_radius": 0.3, "platform_half_angle": 0.2618, )"
      R"("rod_length": 0.25}})";
  CHECK_THROWS_WITH(CreateMechanism(registry, ModelFile::Parse(short_rods, "r.json")),
                    Catch::Contains("rod_length") && Catch::Contains("too short"));
  CHECK(registry.Find("6-RUS").topology->Summary() ==
        "14 bodies, 18 joints, 6 limbs (R-U-S x6), mobility 6");
}

TEST_CASE("limbs6: the staged plan recovers perturbed machines from noise-free data", "[limbs6]") {
  for (const SphereLimbMechanism& nominal : Machines()) {
    CAPTURE(nominal.name());
    ExperimentOptions options;
    options.levels = 3;
    options.range = Range(nominal);
    options.perturb = 1e-3;
    options.noise_sigma = 0.0;
    options.seed = 3;
    const SimulatedExperiment experiment = SimulateExperiment(nominal, options);
    REQUIRE(experiment.skipped == 0);
    const Calibration calibration = Calibrate(
        nominal, std::make_shared<MeasurementSet>(experiment.identify), GaussNewtonOptimizer());
    REQUIRE(calibration.result.stages.size() == 1);
    CHECK(calibration.result.stages[0].name == "limb-spheres");
    CHECK(calibration.result.stages[0].parts.size() == 6);
    const ValidationReport report = ValidateModel(*calibration.identified, experiment.validate);
    CHECK(report.fk_failures == 0);
    CHECK(report.position->max <= 1e-9);
    CHECK(report.orientation->max <= 1e-9);
  }
}

TEST_CASE("limbs: growing spheres with a platform that never turns (a translational 3-UPU)",
          "[limbs6]") {
  limbs::SphereLimbDeclaration declaration;
  declaration.name = "test-3-UPU";
  declaration.path = limbs::CentrePath::kGrowing;
  declaration.platform_side = 1.0;
  limbs::SphereLimbGeometry geometry;
  for (const double degrees : {210.0, 330.0, 90.0}) {
    limbs::SphereLimb limb;
    limb.point = OnCircle(0.3, degrees * M_PI / 180.0);
    limb.e = OnCircle(0.1, degrees * M_PI / 180.0);
    limb.L = 0.5;
    geometry.limbs.push_back(limb);
  }
  const SphereLimbMechanism nominal(declaration, geometry);
  // Input 0: p = (0, 0, sqrt(0.5^2 - 0.2^2)) by symmetry; equal inputs t: (0, 0, sqrt((0.5 +
  // t)^2 - 0.2^2)).
  for (const double t : {0.0, 0.03, -0.02}) {
    const ForwardKinematicsResult fk =
        SolveForwardKinematics(nominal, Eigen::Vector3d::Constant(t));
    REQUIRE(fk.converged());
    const double z = std::sqrt((0.5 + t) * (0.5 + t) - 0.04);
    CHECK((fk.pose.position - Eigen::Vector3d(0, 0, z)).norm() <= 1e-12);
  }
  RandomStream random(6);
  const std::unique_ptr<Mechanism> perturbed = nominal.Perturbed(1e-3, random);
  for (const Mechanism* machine : std::vector<const Mechanism*>{&nominal, perturbed.get()}) {
    for (const Eigen::VectorXd& q : InputGrid(3, 3, 0.04)) {
      const ForwardKinematicsResult fk = SolveForwardKinematics(*machine, q);
      REQUIRE(fk.converged());
      const InverseKinematicsResult ik = machine->InverseKinematics(fk.pose);
      REQUIRE(ik.ok);
      CHECK((ik.inputs - q).lpNorm<Eigen::Infinity>() <= 1e-10);
    }
    const Eigen::Vector3d q(0.01, -0.02, 0.015);
    const Pose pose = RetractPose(SolveForwardKinematics(*machine, q).pose,
                                  (Vector6d() << 1e-3, -2e-3, 1e-3, 0.02, -0.01, 0.03).finished());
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
  // The staged plan: R0, then one growing sphere per limb (e fixed), to the noise-free floor.
  ExperimentOptions options;
  options.levels = 4;
  options.range = 0.04;
  options.perturb = 1e-3;
  options.seed = 3;
  const SimulatedExperiment experiment = SimulateExperiment(nominal, options);
  REQUIRE(experiment.skipped == 0);
  const Calibration calibration = Calibrate(
      nominal, std::make_shared<MeasurementSet>(experiment.identify), GaussNewtonOptimizer());
  REQUIRE(calibration.result.stages.size() == 2);
  CHECK(calibration.result.stages[1].parts.size() == 3);
  const ValidationReport report = ValidateModel(*calibration.identified, experiment.validate);
  CHECK(report.fk_failures == 0);
  CHECK(report.position->max <= 1e-9);
}
