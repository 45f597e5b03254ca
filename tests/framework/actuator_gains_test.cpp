// Actuator gains (framework/actuator_gains.h): the contract's per-limb "gain" for every
// built-in mechanism. Expected values come from the gain's definition (the machine moves g q
// where its closure uses q: FK of the gained machine at q is FK of the plain one at g q),
// round trips through model files, and simulations with known true gains.
#include "pkmcal/framework/actuator_gains.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/model_file.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/plan_building.h"
#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/builtin_mechanisms.h"

using namespace pkmcal;

namespace {

const MechanismRegistry& Registry() {
  static const MechanismRegistry registry = [] {
    MechanismRegistry r;
    RegisterBuiltinMechanisms(r);
    return r;
  }();
  return registry;
}

std::unique_ptr<Mechanism> FromText(const std::string& text) {
  return CreateMechanism(Registry(), ModelFile::Parse(text, "m.json"));
}

std::string ErrorOf(const std::string& text) {
  try {
    FromText(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// The default model of a mechanism, as `pkmcal init` writes it.
ModelFile DefaultModel(const std::string& name) {
  const MechanismType& type = Registry().Find(name);
  ModelWriter nominal;
  type.write_default_nominal(nominal);
  return ModelFile::Create(name, std::move(nominal), name + ".json");
}

// A model file of `machine`, as calibrate and simulate --truth-out write it.
std::string Written(const ModelFile& model, const Mechanism& machine) {
  ModelWriter identified;
  machine.WriteIdentified(identified);
  return model.WithIdentified(std::move(identified)).Format();
}

double PoseDistance(const Pose& a, const Pose& b) {
  return std::max((a.position - b.position).norm(), RotationAngleBetween(a.rotation, b.rotation));
}

Eigen::VectorXd Inputs(int n, double scale) {
  Eigen::VectorXd q(n);
  for (int k = 0; k < n; ++k) q[k] = scale * std::sin(1.3 * k + 0.4);
  return q;
}

struct Case {
  const char* name;
  const char* chain;
  int actuators;
  double range;
};
const Case kCases[] = {
    {"3-PRS", "limb", 3, 0.075}, {"3-RPS", "limb", 3, 0.045}, {"6-UPS", "leg", 6, 0.03}};

}  // namespace

TEST_CASE("A gained machine at inputs q is the plain machine at g q: FK, IK, closure", "[gains]") {
  for (const Case& c : kCases) {
    INFO(c.name);
    const std::unique_ptr<Mechanism> plain = CreateMechanism(Registry(), DefaultModel(c.name));
    Eigen::VectorXd gains(c.actuators);
    for (int k = 0; k < c.actuators; ++k) gains[k] = 1.0 + 0.01 * (k + 1) * (k % 2 ? -1 : 1);
    const GainedMechanism gained(plain->ReExpressed(Pose{}, Pose{}), gains, c.chain);
    const Eigen::VectorXd q = Inputs(c.actuators, 0.6 * c.range);
    const ForwardKinematicsResult a = SolveForwardKinematics(gained, q);
    const ForwardKinematicsResult b = SolveForwardKinematics(*plain, gains.cwiseProduct(q));
    REQUIRE(a.converged());
    REQUIRE(b.converged());
    CHECK(PoseDistance(a.pose, b.pose) < 1e-12);
    // Not the plain machine at q: the gains move the platform (a test that could not fail
    // otherwise).
    CHECK(PoseDistance(a.pose, SolveForwardKinematics(*plain, q).pose) > 1e-5);
    // IK returns the inputs that move the scaled actuators there.
    const InverseKinematicsResult ik = gained.InverseKinematics(a.pose);
    REQUIRE(ik.ok);
    CHECK((ik.inputs - q).lpNorm<Eigen::Infinity>() < 1e-10);
    // d c / d q by central differences.
    Matrix6d J_pose;
    Eigen::MatrixXd J_q;
    Vector6d c0;
    gained.EvaluateClosure(q, a.pose, &c0, {&J_pose, &J_q});
    for (int k = 0; k < c.actuators; ++k) {
      Eigen::VectorXd up = q, down = q;
      up[k] += 1e-7;
      down[k] -= 1e-7;
      Vector6d cu, cd;
      gained.EvaluateClosure(up, a.pose, &cu);
      gained.EvaluateClosure(down, a.pose, &cd);
      CHECK(((cu - cd) / 2e-7 - J_q.col(k)).lpNorm<Eigen::Infinity>() < 1e-6);
    }
  }
}

TEST_CASE("Model files with gains read and write back to the same kinematics", "[gains]") {
  for (const Case& c : kCases) {
    INFO(c.name);
    const ModelFile model = DefaultModel(c.name);
    const std::unique_ptr<Mechanism> nominal = CreateMechanism(Registry(), model);
    CHECK((ActuatorGainsOf(*nominal).array() == 1.0).all());
    // Gains all 1: no "gain" key is written.
    CHECK(Written(model, *nominal).find("\"gain\"") == std::string::npos);
    RandomStream random(11);
    const std::unique_ptr<Mechanism> gained = PerturbActuatorGains(*nominal, 0.01, random);
    const Eigen::VectorXd gains = ActuatorGainsOf(*gained);
    CHECK((gains.array() != 1.0).all());
    const std::string text = Written(model, *gained);
    CHECK(text.find("\"gain\"") != std::string::npos);
    const std::unique_ptr<Mechanism> read = FromText(text);
    CHECK(ActuatorGainsOf(*read) == gains);  // exact: numbers are written to round-trip
    for (double scale : {-0.8, 0.3, 0.9}) {
      const Eigen::VectorXd q = Inputs(c.actuators, scale * c.range);
      const ForwardKinematicsResult a = SolveForwardKinematics(*gained, q);
      const ForwardKinematicsResult b = SolveForwardKinematics(*read, q);
      REQUIRE(a.converged());
      REQUIRE(b.converged());
      CHECK(PoseDistance(a.pose, b.pose) < 1e-12);
    }
    // And once more: what is read writes the same gains.
    CHECK(ActuatorGainsOf(*FromText(Written(model, *read))) == gains);
  }
}

TEST_CASE("A bad gain is refused naming it", "[gains]") {
  const std::string bad =
      R"({"mechanism": "6-UPS", "nominal": {"legs": [
      {"a": [0.5, 0, 0], "b": [0.3, 0.1, 0], "L": 0.66},
      {"a": [0, 0.5, 0], "b": [0.1, 0.3, 0], "L": 0.66},
      {"a": [-0.5, 0, 0], "b": [-0.3, 0.1, 0], "L": 0.66, "gain": -1},
      {"a": [0, -0.5, 0], "b": [0.1, -0.3, 0], "L": 0.66},
      {"a": [0.4, 0.4, 0], "b": [0.2, 0.2, 0], "L": 0.66},
      {"a": [-0.4, -0.4, 0], "b": [-0.2, -0.2, 0], "L": 0.66}]}})";
  const std::string message = ErrorOf(bad);
  CHECK_THAT(message, Catch::Contains("nominal.legs[3].gain") && Catch::Contains("positive"));
  CHECK_THAT(message, Catch::StartsWith("m.json:"));
}

TEST_CASE("An explicit nominal geometry is the identified schema in nominal", "[gains]") {
  for (const Case& c : kCases) {
    INFO(c.name);
    const ModelFile model = DefaultModel(c.name);
    const std::unique_ptr<Mechanism> symmetric = CreateMechanism(Registry(), model);
    // The same machine given explicitly: its identified object as the nominal, with gains.
    RandomStream random(5);
    const std::unique_ptr<Mechanism> gained = PerturbActuatorGains(*symmetric, 0.01, random);
    ModelWriter geometry;
    gained->WriteIdentified(geometry);
    const std::string text = ModelFile::Create(c.name, std::move(geometry), "e.json").Format();
    const std::unique_ptr<Mechanism> explicit_machine = FromText(text);
    CHECK(ActuatorGainsOf(*explicit_machine) == ActuatorGainsOf(*gained));
    const Eigen::VectorXd q = Inputs(c.actuators, 0.5 * c.range);
    const ForwardKinematicsResult a = SolveForwardKinematics(*gained, q);
    const ForwardKinematicsResult b = SolveForwardKinematics(*explicit_machine, q);
    REQUIRE(a.converged());
    REQUIRE(b.converged());
    CHECK(PoseDistance(a.pose, b.pose) < 1e-12);
    // Both forms at once: refused, naming the symmetric key.
    const std::string both =
        std::string(text).replace(text.find("\"nominal\": {") + 12, 0, "\"base_radius\": 0.3, ");
    const std::string message = ErrorOf(both);
    CHECK_THAT(message, Catch::Contains("nominal.base_radius") &&
                            Catch::Contains(c.actuators == 6 ? "'legs'" : "'limbs'"));
  }
}

TEST_CASE("calibrate --gains identifies every actuator's gain with its limb", "[gains]") {
  for (const Case& c : kCases) {
    INFO(c.name);
    const std::unique_ptr<Mechanism> nominal = CreateMechanism(Registry(), DefaultModel(c.name));
    ExperimentOptions experiment_options;
    experiment_options.levels = c.actuators == 6 ? 3 : 6;
    experiment_options.range = c.range;
    experiment_options.perturb = 2e-4;
    experiment_options.perturb_gains = 0.005;
    experiment_options.noise_sigma = 1e-6;
    experiment_options.seed = 3;
    const SimulatedExperiment experiment = SimulateExperiment(*nominal, experiment_options);
    const Eigen::VectorXd truth = ActuatorGainsOf(*experiment.truth);
    REQUIRE((truth.array() != 1.0).all());
    auto data = std::make_shared<MeasurementSet>(experiment.identify);
    CalibrationOptions options;
    options.refine = true;
    options.gains = true;
    const Calibration calibration = Calibrate(*nominal, data, GaussNewtonOptimizer(), options);
    const Eigen::VectorXd identified = ActuatorGainsOf(*calibration.identified);
    INFO("true " << truth.transpose() << "\nidentified " << identified.transpose());
    // Each gain in the report of the stages that identify its limb, with a standard deviation;
    // the last stage's (the refinement's, for the 3-PRS and 3-RPS) is the final estimate's.
    int reported = 0;
    Eigen::VectorXd final_sd = Eigen::VectorXd::Zero(c.actuators);
    for (const StageReport& stage : calibration.result.stages) {
      for (const SubProblemReport& part : stage.parts) {
        for (const auto& [block, values] : part.std_dev_by_block) {
          if (block != GainBlockName(c.chain, part.limb)) continue;
          ++reported;
          REQUIRE(values.size() == 1);
          CHECK(values[0] > 0.0);
          final_sd[part.limb - 1] = values[0];
        }
      }
    }
    INFO("standard deviations " << final_sd.transpose());
    // 1 um noise over +-range: the gains to about 1e-4 or better (their errors were ~5e-3),
    // and each within 4 of its standard deviations of the truth.
    CHECK(final_sd.maxCoeff() < 2e-4);
    for (int k = 0; k < c.actuators; ++k) {
      CHECK(std::abs(identified[k] - truth[k]) < 4.0 * final_sd[k]);
    }
    // 3-PRS and 3-RPS: the planar-linkage and refinement stages, 3 limbs each; 6-UPS: the
    // sphere stage, 6 legs.
    CHECK(reported == 6);
    // Held out: near the truth's floor; without the gains, far above it.
    const double floor = ValidateModel(*experiment.truth, experiment.validate).position->rms;
    const double with = ValidateModel(*calibration.identified, experiment.validate).position->rms;
    options.gains = false;
    const Calibration without = Calibrate(*nominal, data, GaussNewtonOptimizer(), options);
    CHECK((ActuatorGainsOf(*without.identified).array() == 1.0).all());
    const double plain = ValidateModel(*without.identified, experiment.validate).position->rms;
    INFO("floor " << floor << " with gains " << with << " without " << plain);
    CHECK(with < 1.15 * floor);
    CHECK(plain > 1.5 * floor);
  }
}

TEST_CASE("Known gains that are not identified are used as the model gives them", "[gains]") {
  const std::unique_ptr<Mechanism> nominal = CreateMechanism(Registry(), DefaultModel("6-UPS"));
  ExperimentOptions experiment_options;
  experiment_options.levels = 3;
  experiment_options.range = 0.03;
  experiment_options.perturb_gains = 0.01;
  experiment_options.noise_sigma = 0.0;
  const SimulatedExperiment experiment = SimulateExperiment(*nominal, experiment_options);
  auto data = std::make_shared<MeasurementSet>(experiment.all.data);
  // Starting from the true gains (and the true geometry: no --perturb), the fit without
  // --gains keeps them and fits the noise-free data exactly.
  const Calibration calibration = Calibrate(*experiment.truth, data, GaussNewtonOptimizer());
  CHECK(ActuatorGainsOf(*calibration.identified) == ActuatorGainsOf(*experiment.truth));
  CHECK(ValidateModel(*calibration.identified, *data).position->max < 1e-9);
}

TEST_CASE("Data that cannot determine a gain are refused naming the actuator", "[gains]") {
  const std::unique_ptr<Mechanism> nominal = CreateMechanism(Registry(), DefaultModel("3-RPS"));
  ExperimentOptions experiment_options;
  experiment_options.levels = 5;
  experiment_options.range = 0.045;
  SimulatedExperiment experiment = SimulateExperiment(*nominal, experiment_options);
  // Actuator 2 at 0 in every row: the rows with q2 = 0 only.
  auto data = std::make_shared<MeasurementSet>();
  data->source = "d.csv";
  for (const Measurement& m : experiment.all.data.rows) {
    if (m.inputs[1] == 0.0) data->rows.push_back(m);
  }
  REQUIRE(data->rows.size() == 25);
  CalibrationOptions options;
  options.gains = true;
  CHECK_THROWS_MATCHES(Calibrate(*nominal, data, GaussNewtonOptimizer(), options),
                       DegenerateDataError,
                       Catch::Matchers::Predicate<DegenerateDataError>([](const auto& e) {
                         const std::string what = e.what();
                         return what.find("actuator 2") != std::string::npos &&
                                what.find("limb2.gain") != std::string::npos;
                       }));
}

namespace {

// A mechanism whose plan never declares its inputs (as a plugin written before gains): every
// call forwards to a 6-UPS, whose plan is built as without --gains.
class UndeclaredInputs final : public Mechanism {
 public:
  explicit UndeclaredInputs(std::unique_ptr<Mechanism> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return "undeclared"; }
  int num_actuators() const override { return inner_->num_actuators(); }
  void EvaluateClosure(const Eigen::VectorXd& q, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& j) const override {
    inner_->EvaluateClosure(q, pose, c, j);
  }
  Pose InitialGuess(const Eigen::VectorXd& q) const override { return inner_->InitialGuess(q); }
  InverseKinematicsResult InverseKinematics(const Pose& pose) const override {
    return inner_->InverseKinematics(pose);
  }
  void WriteIdentified(ModelWriter& identified) const override {
    inner_->WriteIdentified(identified);
  }
  std::unique_ptr<Mechanism> ReExpressed(const Pose& base, const Pose& tool) const override {
    return std::make_unique<UndeclaredInputs>(inner_->ReExpressed(base, tool));
  }
  std::unique_ptr<Mechanism> Perturbed(double scale, RandomStream& random) const override {
    return std::make_unique<UndeclaredInputs>(inner_->Perturbed(scale, random));
  }
  std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(std::shared_ptr<const MeasurementSet> data,
                                                       const CalibrationOptions&) const override {
    return inner_->MakeCalibrationPlan(std::move(data), CalibrationOptions{});
  }
  double PlatformRadius() const override { return inner_->PlatformRadius(); }
  double BaseRadius() const override { return inner_->BaseRadius(); }

 private:
  std::unique_ptr<Mechanism> inner_;
};

}  // namespace

TEST_CASE("A plan that identifies no gain is refused with --gains, naming the actuator",
          "[gains]") {
  const std::unique_ptr<Mechanism> ups6 = CreateMechanism(Registry(), DefaultModel("6-UPS"));
  const GainedMechanism machine(
      std::make_shared<UndeclaredInputs>(ups6->ReExpressed(Pose{}, Pose{})),
      Eigen::VectorXd::Ones(6), "leg");
  auto data = std::make_shared<MeasurementSet>();
  CalibrationOptions options;
  // Without --gains the plan is accepted, with the gains' starting values in it.
  const std::unique_ptr<CalibrationPlan> plan = machine.MakeCalibrationPlan(data, options);
  CHECK(plan->initial().Has("leg6.gain"));
  CHECK(ScalarValue(plan->initial(), "leg6.gain") == 1.0);
  options.gains = true;
  CHECK_THROWS_WITH(machine.MakeCalibrationPlan(data, options),
                    Catch::Contains("--gains") && Catch::Contains("actuator 1 (leg1.gain)"));
}
