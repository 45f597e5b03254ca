#include "pkmcal/framework/actuator_gains.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/plan_building.h"

namespace pkmcal {

std::string GainBlockName(std::string_view chain, int number) {
  return ChainBlockName(chain, number, "gain");
}

std::string GainSummary(const Mechanism& identified, const CalibrationResult& result) {
  const auto* gained = dynamic_cast<const GainedMechanism*>(&identified);
  if (!gained) return {};
  std::string summary;
  for (int k = 1; k <= gained->gains().size(); ++k) {
    const std::string block = GainBlockName(gained->chain(), k);
    double sd = -1.0;
    for (const StageReport& stage : result.stages) {
      for (const SubProblemReport& part : stage.parts) {
        for (const auto& [name, values] : part.std_dev_by_block) {
          if (name == block && values.size() == 1) sd = values[0];
        }
      }
    }
    if (sd < 0.0) continue;
    if (!summary.empty()) summary += ", ";
    summary +=
        fmt::format("{}{} {:.6f} (sd {:.2g})", gained->chain(), k, gained->gains()[k - 1], sd);
  }
  return summary;
}

std::vector<std::string> WithGainBlocks(std::vector<std::string> blocks, std::string_view chain,
                                        int chains, const CalibrationOptions& options) {
  if (options.gains) {
    for (int k = 1; k <= chains; ++k) blocks.push_back(GainBlockName(chain, k));
  }
  return blocks;
}

GainedMechanism::GainedMechanism(std::shared_ptr<const Mechanism> inner, Eigen::VectorXd gains,
                                 std::string chain)
    : inner_(std::move(inner)), gains_(std::move(gains)), chain_(std::move(chain)) {
  if (gains_.size() != inner_->num_actuators()) {
    throw Error(fmt::format("{}: {} gains for {} actuators", inner_->name(), gains_.size(),
                            inner_->num_actuators()));
  }
  unit_ = (gains_.array() == 1.0).all();
}

Eigen::VectorXd GainedMechanism::Scaled(const Eigen::VectorXd& inputs) const {
  return gains_.cwiseProduct(inputs);
}

void GainedMechanism::EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                                      const ClosureJacobians& jacobians) const {
  if (unit_) {  // the common case, without a copy of the inputs
    inner_->EvaluateClosure(inputs, pose, c, jacobians);
    return;
  }
  inner_->EvaluateClosure(Scaled(inputs), pose, c, jacobians);
  // d c / d q = (d c / d(g q)) diag(g).
  if (jacobians.J_c_inputs) *jacobians.J_c_inputs = *jacobians.J_c_inputs * gains_.asDiagonal();
}

Pose GainedMechanism::InitialGuess(const Eigen::VectorXd& inputs) const {
  if (unit_) return inner_->InitialGuess(inputs);
  return inner_->InitialGuess(Scaled(inputs));
}

bool GainedMechanism::InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const {
  if (unit_) return inner_->InWorkingAssemblyMode(inputs, pose);
  return inner_->InWorkingAssemblyMode(Scaled(inputs), pose);
}

std::vector<std::string> GainedMechanism::IndependentCoordinates() const {
  return inner_->IndependentCoordinates();
}

Eigen::VectorXd GainedMechanism::IndependentCoordinatesOf(const Pose& pose) const {
  return inner_->IndependentCoordinatesOf(pose);
}

std::optional<Pose> GainedMechanism::CompletePose(const Eigen::VectorXd& independent,
                                                  std::string* why) const {
  return inner_->CompletePose(independent, why);
}

InverseKinematicsResult GainedMechanism::InverseKinematics(const Pose& pose) const {
  InverseKinematicsResult result = inner_->InverseKinematics(pose);
  if (result.ok && !unit_) result.inputs = result.inputs.cwiseQuotient(gains_);
  return result;
}

void GainedMechanism::WriteIdentified(ModelWriter& identified) const {
  inner_->WriteIdentified(identified);
  if (unit_) return;  // the default: files stay as they were
  const std::string key = chain_ + "s";
  if (identified.ArraySize(key) != gains_.size()) {
    throw Error(
        fmt::format("{}: the identified geometry has no array '{}' of {} {}s for the "
                    "actuator gains",
                    name(), key, gains_.size(), chain_));
  }
  for (int k = 0; k < gains_.size(); ++k) identified.SetInElement(key, k, "gain", gains_[k]);
}

std::unique_ptr<Mechanism> GainedMechanism::ReExpressed(const Pose& base_frame,
                                                        const Pose& tool_frame) const {
  return std::make_unique<GainedMechanism>(inner_->ReExpressed(base_frame, tool_frame), gains_,
                                           chain_);
}

std::unique_ptr<Mechanism> GainedMechanism::Perturbed(double scale, RandomStream& random) const {
  return std::make_unique<GainedMechanism>(inner_->Perturbed(scale, random), gains_, chain_);
}

std::unique_ptr<CalibrationPlan> GainedMechanism::MakeCalibrationPlan(
    std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const {
  std::unique_ptr<CalibrationPlan> plan = inner_->MakeCalibrationPlan(std::move(data), options);
  if (!plan) throw Error(fmt::format("the {} declares no calibration plan", name()));
  for (int k = 1; k <= gains_.size(); ++k) {
    const std::string block = GainBlockName(chain_, k);
    if (!plan->initial().Has(block)) plan->initial().AddScalar(block, gains_[k - 1]);
    if (!options.gains) continue;
    const bool identified =
        std::any_of(plan->stages().begin(), plan->stages().end(), [&block](const Stage& stage) {
          return std::find(stage.produces.begin(), stage.produces.end(), block) !=
                 stage.produces.end();
        });
    if (!identified) {
      throw Error(fmt::format(
          "--gains: the {} plan identifies no gain of actuator {} ({}): its stages do not "
          "declare the input their constraints use (TakeActuatorInput, docs/gains.md)",
          name(), k, block));
    }
  }
  return plan;
}

std::unique_ptr<Mechanism> GainedMechanism::WithParameters(const ParameterStore& parameters) const {
  Eigen::VectorXd gains = gains_;
  for (int k = 1; k <= gains.size(); ++k) {
    const std::string block = GainBlockName(chain_, k);
    if (parameters.Has(block)) gains[k - 1] = ScalarValue(parameters, block);
  }
  return std::make_unique<GainedMechanism>(inner_->WithParameters(parameters), gains, chain_);
}

std::unique_ptr<ParameterStore> GainedMechanism::Parameters() const { return inner_->Parameters(); }

Eigen::MatrixXd GainedMechanism::ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                                          const Pose& pose) const {
  return inner_->ClosureParameterJacobian(Scaled(inputs), pose);
}

std::unique_ptr<Mechanism> WithActuatorGains(std::unique_ptr<Mechanism> machine,
                                             const Eigen::VectorXd& gains, std::string chain) {
  if (const auto* gained = dynamic_cast<const GainedMechanism*>(machine.get())) {
    return std::make_unique<GainedMechanism>(gained->shared_inner(), gains, std::move(chain));
  }
  return std::make_unique<GainedMechanism>(std::move(machine), gains, std::move(chain));
}

Eigen::VectorXd ActuatorGainsOf(const Mechanism& machine) {
  if (const auto* gained = dynamic_cast<const GainedMechanism*>(&machine)) return gained->gains();
  return Eigen::VectorXd::Ones(machine.num_actuators());
}

Eigen::VectorXd ReadActuatorGains(const ModelNode& geometry, std::string_view chain,
                                  int num_actuators) {
  Eigen::VectorXd gains = Eigen::VectorXd::Ones(num_actuators);
  const std::string key = std::string(chain) + "s";
  if (!geometry.IsObject() || !geometry.Has(key)) return gains;
  const ModelNode limbs = geometry.Child(key);
  if (!limbs.IsArray()) return gains;  // the mechanism's reader says what is wrong
  for (int k = 0; k < std::min(limbs.Size(), num_actuators); ++k) {
    const ModelNode limb = limbs.Element(k);
    if (!limb.IsObject() || !limb.Has("gain")) continue;
    const ModelNode gain = limb.Child("gain");
    const double g = gain.AsNumber();
    if (!(g > 0.0)) gain.Fail(fmt::format("an actuator gain must be positive, is {}", g));
    gains[k] = g;
  }
  return gains;
}

std::unique_ptr<Mechanism> PerturbActuatorGains(const Mechanism& machine, double sigma,
                                                RandomStream& random) {
  Eigen::VectorXd gains = ActuatorGainsOf(machine);
  for (int k = 0; k < gains.size(); ++k) gains[k] *= 1.0 + random.Gaussian(sigma);
  if (!(gains.array() > 0.0).all()) {
    throw Error(fmt::format("gains perturbed by {}: a drawn gain is not positive", sigma));
  }
  if (const auto* gained = dynamic_cast<const GainedMechanism*>(&machine)) {
    return std::make_unique<GainedMechanism>(gained->shared_inner(), gains, gained->chain());
  }
  // A copy of an unwrapped machine: re-expressed in its own frames.
  return std::make_unique<GainedMechanism>(machine.ReExpressed(Pose{}, Pose{}), gains, "limb");
}

std::vector<ParameterBlock*> ActuatorInput::Blocks(SubProblem& part,
                                                   std::vector<ParameterBlock*> blocks) const {
  if (with_gain()) blocks.push_back(&part.blocks->Get(gain_block));
  return blocks;
}

void ActuatorInput::WriteBack(const ParameterStore& solved, ParameterStore& parameters) const {
  if (with_gain()) parameters.Put(solved.Get(gain_block));
}

ActuatorInput TakeActuatorInput(SubProblem& part, const ParameterStore& parameters,
                                const MeasurementSet& data, std::string_view chain, int actuator,
                                const CalibrationOptions& options) {
  ActuatorInput input;
  input.inputs = ActuatorInputs(data, actuator);
  const std::string block = GainBlockName(chain, actuator);
  const double gain = parameters.Has(block) ? ScalarValue(parameters, block) : 1.0;
  if (!options.gains) {
    if (gain != 1.0) {
      for (double& q : input.inputs) q *= gain;
    }
    return input;
  }
  if (!part.problem) throw Error(fmt::format("{}: TakeActuatorInput before the problem", block));
  const auto [low, high] = std::minmax_element(input.inputs.begin(), input.inputs.end());
  if (input.inputs.empty() || *low == *high) {
    throw DegenerateDataError(fmt::format(
        "{}: the input of actuator {} is {} in every row: the data cannot determine its gain "
        "{} (--gains needs every actuator moved)",
        part.label, actuator, input.inputs.empty() ? 0.0 : *low, block));
  }
  if (!part.blocks->Has(block)) {
    if (parameters.Has(block)) {
      part.blocks->Add(parameters.Get(block));
    } else {
      part.blocks->AddScalar(block, 1.0);
    }
  }
  part.problem->SetFree(block);
  input.gain_block = block;
  return input;
}

}  // namespace pkmcal
