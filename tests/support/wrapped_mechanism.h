#pragma once
// A mechanism that forwards everything to another one under a name of its own, with one
// deliberate fault, for showing that the conformance kit (pkmcal/framework/conformance.h) and
// the degeneracy diagnosis (identifiability.h) catch it:
//   kNone            a faithful copy (only its name and, in the type, its topology differ);
//   kInputJacobian   d(closure)/d(q1) with the wrong sign (forward kinematics unaffected);
//   kPoseJacobian    d(closure)/d(pose) column 1 with the wrong sign;
//   kInverse         inverse kinematics 0.1 mm (or mrad) off in q1;
//   kStructural      a plan with an extra stage whose two offsets only ever appear as their
//                    sum: rank deficient on any data.
// Header-only: the test plugin (tests/plugins/test_plugin_faults.cpp) and the Catch2 tests
// both use it.

#include <memory>
#include <string>
#include <utility>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/constraint.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/framework/parameter_block.h"

namespace pkmcal::testing {

enum class Fault { kNone, kInputJacobian, kPoseJacobian, kInverse, kStructural };

// r_i = a + b, one residual per row: a and b never appear apart.
class OffsetSum final : public Constraint {
 public:
  explicit OffsetSum(int rows) : rows_(rows) {}
  std::string Name() const override { return "offset sum"; }
  int NumResiduals() const override { return rows_; }
  std::vector<int> BlockSizes() const override { return {1, 1}; }
  std::vector<std::string> BlockRoles() const override { return {"a", "b"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    for (int i = 0; i < rows_; ++i) residuals[i] = blocks[0][0] + blocks[1][0];
    for (int k = 0; k < 2; ++k) {
      if (jacobians && jacobians[k]) {
        for (int i = 0; i < rows_; ++i) jacobians[k][i] = 1.0;
      }
    }
  }

 private:
  int rows_;
};

class WrappedMechanism final : public Mechanism {
 public:
  WrappedMechanism(std::string name, Fault fault, std::unique_ptr<Mechanism> inner)
      : name_(std::move(name)), fault_(fault), inner_(std::move(inner)) {}

  std::string name() const override { return name_; }
  int num_actuators() const override { return inner_->num_actuators(); }
  void EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians = {}) const override {
    inner_->EvaluateClosure(inputs, pose, c, jacobians);
    if (fault_ == Fault::kInputJacobian && jacobians.J_c_inputs) {
      jacobians.J_c_inputs->col(0) *= -1.0;
    }
    if (fault_ == Fault::kPoseJacobian && jacobians.J_c_pose) jacobians.J_c_pose->col(0) *= -1.0;
  }
  Pose InitialGuess(const Eigen::VectorXd& inputs) const override {
    return inner_->InitialGuess(inputs);
  }
  bool InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const override {
    return inner_->InWorkingAssemblyMode(inputs, pose);
  }
  std::vector<std::string> IndependentCoordinates() const override {
    return inner_->IndependentCoordinates();
  }
  Eigen::VectorXd IndependentCoordinatesOf(const Pose& pose) const override {
    return inner_->IndependentCoordinatesOf(pose);
  }
  std::optional<Pose> CompletePose(const Eigen::VectorXd& independent,
                                   std::string* why) const override {
    return inner_->CompletePose(independent, why);
  }
  InverseKinematicsResult InverseKinematics(const Pose& pose) const override {
    InverseKinematicsResult result = inner_->InverseKinematics(pose);
    if (fault_ == Fault::kInverse && result.ok) result.inputs[0] += 1e-4;
    return result;
  }
  void WriteIdentified(ModelWriter& identified) const override {
    inner_->WriteIdentified(identified);
  }
  std::unique_ptr<Mechanism> ReExpressed(const Pose& base_frame,
                                         const Pose& tool_frame) const override {
    return Wrap(inner_->ReExpressed(base_frame, tool_frame));
  }
  std::unique_ptr<Mechanism> Perturbed(double scale, RandomStream& random) const override {
    return Wrap(inner_->Perturbed(scale, random));
  }
  std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(
      std::shared_ptr<const MeasurementSet> data,
      const CalibrationOptions& options) const override {
    const int rows = static_cast<int>(data->rows.size());
    std::unique_ptr<CalibrationPlan> plan = inner_->MakeCalibrationPlan(std::move(data), options);
    if (fault_ != Fault::kStructural) return plan;
    plan->initial().AddScalar("offset_a", 0.0);
    plan->initial().AddScalar("offset_b", 0.0);
    Stage stage;
    stage.name = "offsets";
    stage.consumes = {"offset_a", "offset_b"};
    stage.produces = {"offset_a", "offset_b"};
    stage.build = [rows](const ParameterStore& parameters) {
      SubProblem part;
      part.label = "offsets";
      part.blocks->Add(parameters.Get("offset_a"));
      part.blocks->Add(parameters.Get("offset_b"));
      part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
      part.problem->AddTerm(std::make_shared<OffsetSum>(rows), {"offset_a", "offset_b"});
      part.problem->SetFree("offset_a");
      part.problem->SetFree("offset_b");
      part.write_back = [](const ParameterStore& solved, ParameterStore& into) {
        into.Get("offset_a").value = solved.Get("offset_a").value;
        into.Get("offset_b").value = solved.Get("offset_b").value;
      };
      std::vector<SubProblem> parts;
      parts.push_back(std::move(part));
      return parts;
    };
    plan->AddStage(std::move(stage));
    return plan;
  }
  std::unique_ptr<Mechanism> WithParameters(const ParameterStore& parameters) const override {
    return Wrap(inner_->WithParameters(parameters));
  }
  std::unique_ptr<ParameterStore> Parameters() const override { return inner_->Parameters(); }
  Eigen::MatrixXd ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                           const Pose& pose) const override {
    return inner_->ClosureParameterJacobian(inputs, pose);
  }
  double PlatformRadius() const override { return inner_->PlatformRadius(); }
  double BaseRadius() const override { return inner_->BaseRadius(); }

 private:
  std::unique_ptr<Mechanism> Wrap(std::unique_ptr<Mechanism> inner) const {
    return std::make_unique<WrappedMechanism>(name_, fault_, std::move(inner));
  }

  std::string name_;
  Fault fault_;
  std::unique_ptr<Mechanism> inner_;
};

/// The type `base` under `name`, its machines wrapped with `fault`.
inline MechanismType WrappedType(const MechanismType& base, const std::string& name, Fault fault) {
  MechanismType type = base;
  type.name = name;
  type.library = nullptr;
  const auto create = base.create;
  type.create = [name, fault, create](
                    const ModelNode& nominal,
                    const std::optional<ModelNode>& identified) -> std::unique_ptr<Mechanism> {
    return std::make_unique<WrappedMechanism>(name, fault, create(nominal, identified));
  };
  return type;
}

}  // namespace pkmcal::testing
