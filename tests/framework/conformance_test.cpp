// The conformance kit (conformance.h) and the degeneracy diagnosis (identifiability.h) catch
// deliberate faults: built-in mechanisms wrapped with one fault each (tests/support/
// wrapped_mechanism.h). The expected failures follow from the injected faults alone: a sign
// flip makes a Jacobian column differ from finite differences by twice its norm; an IK off by
// 1e-4 in q1 gives |IK(FK(q)) - q| = 1e-4 exactly; two offsets that only appear as their sum
// leave a one-dimensional null space on any data.
#include "pkmcal/framework/conformance.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <memory>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/identifiability.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/builtin_mechanisms.h"
#include "support/wrapped_mechanism.h"

using namespace pkmcal;
using Catch::Matchers::Contains;
using testing::Fault;

namespace {

const ConformanceCheck& Find(const ConformanceReport& report, const std::string& name) {
  const auto it = std::find_if(report.checks.begin(), report.checks.end(),
                               [&](const ConformanceCheck& c) { return c.name == name; });
  REQUIRE(it != report.checks.end());
  return *it;
}

MechanismType Faulty(const std::string& base, Fault fault) {
  MechanismRegistry builtins;
  RegisterBuiltinMechanisms(builtins);
  return testing::WrappedType(builtins.Find(base), "faulty-" + base, fault);
}

std::unique_ptr<Mechanism> DefaultMachine(const MechanismType& type) {
  MechanismRegistry registry;
  registry.Register(type);
  ModelWriter nominal;
  type.write_default_nominal(nominal);
  return CreateMechanism(registry, ModelFile::Create(type.name, std::move(nominal)));
}

std::string Lines(const ConformanceReport& report) {
  std::string text;
  for (const ConformanceCheck& c : report.checks) text += c.Line() + "\n";
  return text;
}

}  // namespace

TEST_CASE("Conformance kit: a faithful wrapper passes every check", "[conformance]") {
  // The kit must not fail what is right: the same 3-PRS under another name.
  const ConformanceReport report = CheckMechanism(Faulty("3-PRS", Fault::kNone));
  CAPTURE(Lines(report));
  CHECK(report.passed());
  CHECK(report.checks.size() == 8);
}

TEST_CASE("Conformance kit: a wrong sign in the input Jacobian fails the Jacobian check",
          "[conformance]") {
  ConformanceOptions options;
  options.identifiability = false;  // the plan is the inner mechanism's: unaffected
  const ConformanceReport report = CheckMechanism(Faulty("3-PRS", Fault::kInputJacobian), options);
  CAPTURE(Lines(report));
  const ConformanceCheck& jacobian = Find(report, "closure-jacobian-pose");
  CHECK_FALSE(jacobian.passed);
  // |fd - J| = 2|J col| against 1 + |J col|: at least 2|J|/(1+|J|), which for a prismatic
  // limb's column (|J col| about 1, the sign of one P input into its closure rows) is ~1.
  CHECK(jacobian.worst > 0.5);
  CHECK_THAT(jacobian.detail, Contains("input column 1"));
  // Forward kinematics does not use d/dq: the other kinematics checks still pass.
  CHECK(Find(report, "ik-fk").passed);
  CHECK(Find(report, "model-read-back").passed);
  CHECK(report.failed() == std::vector<std::string>{"closure-jacobian-pose"});
  CHECK_THAT(jacobian.Line(), Contains("FAIL closure-jacobian-pose"));
}

TEST_CASE("Conformance kit: a wrong sign in the pose Jacobian fails the Jacobian check",
          "[conformance]") {
  ConformanceOptions options;
  options.identifiability = false;
  const ConformanceReport report = CheckMechanism(Faulty("6-UPS", Fault::kPoseJacobian), options);
  CAPTURE(Lines(report));
  const ConformanceCheck& jacobian = Find(report, "closure-jacobian-pose");
  CHECK_FALSE(jacobian.passed);
  CHECK(jacobian.worst > 0.1);
  CHECK_FALSE(report.passed());
}

TEST_CASE("Conformance kit: a wrong inverse kinematics fails ik-fk and fk-ik", "[conformance]") {
  ConformanceOptions options;
  options.identifiability = false;
  const ConformanceReport report = CheckMechanism(Faulty("linear-delta", Fault::kInverse), options);
  CAPTURE(Lines(report));
  const ConformanceCheck& ik = Find(report, "ik-fk");
  CHECK_FALSE(ik.passed);
  CHECK(ik.worst == Approx(1e-4).epsilon(1e-6));  // the injected error, on every point
  CHECK_FALSE(Find(report, "fk-ik").passed);
  CHECK(Find(report, "closure-jacobian-pose").passed);
  const std::vector<std::string> failed = report.failed();
  CHECK(failed == std::vector<std::string>{"ik-fk", "fk-ik"});
}

TEST_CASE("Conformance kit: offsets that never appear apart fail identifiability",
          "[conformance]") {
  const ConformanceReport report = CheckMechanism(Faulty("3-PRS", Fault::kStructural));
  CAPTURE(Lines(report));
  const ConformanceCheck& identifiability = Find(report, "identifiability");
  CHECK_FALSE(identifiability.passed);
  CHECK_THAT(identifiability.detail, Contains("structural"));
  CHECK_THAT(identifiability.detail, Contains("offset_a"));
  CHECK(report.failed() == std::vector<std::string>{"identifiability"});
}

TEST_CASE("Conformance kit: what a mechanism throws is a failed check, not the kit's",
          "[conformance]") {
  MechanismType type = Faulty("3-PRS", Fault::kNone);
  type.create = [](const ModelNode&,
                   const std::optional<ModelNode>&) -> std::unique_ptr<Mechanism> {
    throw Error("no machine today");
  };
  const ConformanceReport report = CheckMechanism(type);
  REQUIRE(report.checks.size() == 1);
  CHECK(report.checks[0].name == "build");
  CHECK_THAT(report.checks[0].detail, Contains("no machine today"));
  CHECK_FALSE(report.passed());
}

TEST_CASE("Degeneracy: structural on any data, or the data's", "[identifiability]") {
  MechanismRegistry builtins;
  RegisterBuiltinMechanisms(builtins);
  const double range = builtins.Find("3-PRS").default_input_range;
  const CalibrationOptions options;
  // The 3-PRS's plan is determined on a full grid; the faulty plan's offsets are not.
  CHECK_FALSE(StructuralDeficiency(*DefaultMachine(builtins.Find("3-PRS")), options, {}, range));
  const std::unique_ptr<Mechanism> faulty = DefaultMachine(Faulty("3-PRS", Fault::kStructural));
  const std::optional<std::string> structural = StructuralDeficiency(*faulty, options, {}, range);
  REQUIRE(structural);
  CHECK_THAT(*structural, Contains("offset_a") && Contains("offset_b"));

  // The data's fault: one configuration measured 12 times determines no limb's plane; a full
  // grid does.
  const std::unique_ptr<Mechanism> prs = DefaultMachine(builtins.Find("3-PRS"));
  ExperimentOptions experiment;
  experiment.noise_sigma = 5e-6;
  experiment.inputs.assign(12, Eigen::Vector3d(0.01, -0.02, 0.03));
  const SimulatedExperiment repeated = SimulateExperiment(*prs, experiment);
  auto data = std::make_shared<const MeasurementSet>(repeated.identify);
  std::string message;
  try {
    Calibrate(*prs, data, GaussNewtonOptimizer(), options);
  } catch (const DegenerateDataError& e) {
    message = e.what();
  }
  REQUIRE_FALSE(message.empty());
  const std::string data_fault = ClassifyDegeneracy(message, *prs, options, {}, range);
  CHECK_THAT(data_fault, Contains(message));
  CHECK_THAT(data_fault, Contains("(the data's:"));
  CHECK_THAT(data_fault, !Contains("structural"));

  // The structural fault shows on good data too, and is named so.
  const SimulatedExperiment good = SimulateExperiment(*faulty, ExperimentOptions{});
  message.clear();
  try {
    Calibrate(*faulty, std::make_shared<const MeasurementSet>(good.identify),
              GaussNewtonOptimizer(), options);
  } catch (const DegenerateDataError& e) {
    message = e.what();
  }
  REQUIRE_THAT(message, Contains("offset_a"));
  const std::string structural_fault = ClassifyDegeneracy(message, *faulty, options, {}, range);
  CHECK_THAT(structural_fault, Contains("(structural:"));
  CHECK_THAT(structural_fault, Contains("never appear apart"));
}

TEST_CASE("Identifiability: the deltas' plans keep the platform joints e, and say so",
          "[identifiability]") {
  MechanismRegistry builtins;
  RegisterBuiltinMechanisms(builtins);
  for (const char* name : {"linear-delta", "rotary-delta"}) {
    CAPTURE(name);
    const std::unique_ptr<Mechanism> machine = DefaultMachine(builtins.Find(name));
    const SimulatedExperiment sim = SimulateExperiment(*machine, ExperimentOptions{});
    auto data = std::make_shared<const MeasurementSet>(sim.identify);
    const Calibration result = Calibrate(*machine, data, GaussNewtonOptimizer(), {});
    CHECK(result.not_identified == std::vector<std::string>{"limb1.e", "limb2.e", "limb3.e"});
  }
  // The seed's two steps and the refinement identify the whole 3-PRS.
  const std::unique_ptr<Mechanism> prs = DefaultMachine(builtins.Find("3-PRS"));
  const SimulatedExperiment sim = SimulateExperiment(*prs, ExperimentOptions{});
  CalibrationOptions refine;
  refine.refine = true;
  const Calibration result = Calibrate(*prs, std::make_shared<const MeasurementSet>(sim.identify),
                                       GaussNewtonOptimizer(), refine);
  CHECK(result.not_identified.empty());
}
