#pragma once
// Actuator gains: framework machinery every mechanism, built-in or plugin, gets.
//
// Each limb's actuator has a gain g (the contract's per-limb "gain", default 1): the machine
// moves g q wherever its closure uses the input q (a lead-screw pitch or encoder scale off by
// a fraction, a transmission ratio known only roughly). A mechanism never sees its gains:
//
// - GainedMechanism wraps any mechanism and scales the inputs for closure, forward and inverse
//   kinematics, simulation and re-expression; CreateMechanism wraps every machine it builds,
//   with the gains read from the limb objects of the model file (ReadActuatorGains), and the
//   wrapper writes them back (a "gain" key in each limb object, when a gain is not 1).
// - A calibration plan declares which input a limb's constraint uses with TakeActuatorInput:
//   a gain the stage identifies (CalibrationOptions::gains) becomes the free block
//   "<chain><k>.gain" that the constraint reads last (ActuatedConstraint), a known gain is
//   folded into the inputs. GainedMechanism puts the gains' starting values into every plan.
//
// The methods that fit all parameters at once (simultaneous, full-pose) keep the gains fixed.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/model_node.h"

namespace pkmcal {

/// "limb2.gain": the name of chain `number`'s gain block (chains numbered from 1).
std::string GainBlockName(std::string_view chain, int number);

/// "leg1 0.93973 (sd 0.0022), leg2 ...": the identified machine's gains with the standard
/// deviations of the last stage that identified each (empty when no stage identified one).
std::string GainSummary(const Mechanism& identified, const CalibrationResult& result);

/// `blocks` and, with options.gains, the gain blocks of chains 1..`chains`: what a stage that
/// calls TakeActuatorInput for every chain produces.
std::vector<std::string> WithGainBlocks(std::vector<std::string> blocks, std::string_view chain,
                                        int chains, const CalibrationOptions& options);

/// A machine whose actuator k moves gains[k] q_k where `inner` uses q_k. `chain` names the
/// limbs in files and block names ("limb" for limbs[k] and limbK.gain, "leg" for legs).
class GainedMechanism final : public Mechanism {
 public:
  GainedMechanism(std::shared_ptr<const Mechanism> inner, Eigen::VectorXd gains, std::string chain);

  const Mechanism& inner() const { return *inner_; }
  const std::shared_ptr<const Mechanism>& shared_inner() const { return inner_; }
  const Eigen::VectorXd& gains() const { return gains_; }
  const std::string& chain() const { return chain_; }
  /// The effective inputs g .* q.
  Eigen::VectorXd Scaled(const Eigen::VectorXd& inputs) const;

  std::string name() const override { return inner_->name(); }
  int num_actuators() const override { return inner_->num_actuators(); }
  void EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians = {}) const override;
  Pose InitialGuess(const Eigen::VectorXd& inputs) const override;
  bool InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const override;
  std::vector<std::string> IndependentCoordinates() const override;
  Eigen::VectorXd IndependentCoordinatesOf(const Pose& pose) const override;
  std::optional<Pose> CompletePose(const Eigen::VectorXd& independent,
                                   std::string* why) const override;
  InverseKinematicsResult InverseKinematics(const Pose& pose) const override;
  /// The inner machine's `identified` object, with "gain" in each limb object when any gain
  /// differs from 1.
  void WriteIdentified(ModelWriter& identified) const override;
  std::unique_ptr<Mechanism> ReExpressed(const Pose& base_frame,
                                         const Pose& tool_frame) const override;
  /// The inner machine perturbed; the gains stay (PerturbActuatorGains draws those).
  std::unique_ptr<Mechanism> Perturbed(double scale, RandomStream& random) const override;
  /// The inner machine's plan, with every gain block's starting value in its initial values;
  /// with options.gains, Error unless the plan identifies every gain.
  std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(
      std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const override;
  /// The inner machine's WithParameters, with the gains of the store's gain blocks (this
  /// machine's where the store has none).
  std::unique_ptr<Mechanism> WithParameters(const ParameterStore& parameters) const override;
  /// The inner machine's parameters (without the gains, which these methods keep fixed).
  std::unique_ptr<ParameterStore> Parameters() const override;
  Eigen::MatrixXd ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                           const Pose& pose) const override;
  double PlatformRadius() const override { return inner_->PlatformRadius(); }
  double BaseRadius() const override { return inner_->BaseRadius(); }

 private:
  std::shared_ptr<const Mechanism> inner_;
  Eigen::VectorXd gains_;
  std::string chain_;
  bool unit_ = false;  ///< every gain exactly 1: calls pass straight through
};

/// `machine` with these gains: its inner machine re-wrapped when it is a GainedMechanism.
std::unique_ptr<Mechanism> WithActuatorGains(std::unique_ptr<Mechanism> machine,
                                             const Eigen::VectorXd& gains, std::string chain);
/// The gains of a machine (all 1 for one that is not a GainedMechanism).
Eigen::VectorXd ActuatorGainsOf(const Mechanism& machine);

/// The optional "gain" of each object of `geometry`'s array "<chain>s" (1 where absent, and
/// all 1 without such an array): finite and positive, else InvalidValueError naming it.
Eigen::VectorXd ReadActuatorGains(const ModelNode& geometry, std::string_view chain,
                                  int num_actuators);

/// A machine whose gains are its own (1 for a default model) times 1 + N(0, sigma^2) each,
/// drawn from `random` in actuator order (`simulate --perturb-gains`). Error if a drawn gain
/// is not positive.
std::unique_ptr<Mechanism> PerturbActuatorGains(const Mechanism& machine, double sigma,
                                                RandomStream& random);

/// How a limb's constraint takes actuator `actuator`'s input (numbered from 1) in a plan's
/// sub-problem: from TakeActuatorInput.
struct ActuatorInput {
  /// Every row's input, in row order: q when the gain is identified (the constraint reads the
  /// gain block), g q when it is known (its value in the plan's parameters, 1 if absent).
  std::vector<double> inputs;
  /// The gain's block in the sub-problem, free, when this stage identifies it; else empty.
  std::string gain_block;
  bool with_gain() const { return !gain_block.empty(); }
  /// `blocks` (the constraint's own, looked up in the sub-problem) and the gain block last,
  /// when the constraint takes it.
  std::vector<ParameterBlock*> Blocks(SubProblem& part, std::vector<ParameterBlock*> blocks) const;
  /// Copies the solved gain into the plan's parameters (for a sub-problem's write_back);
  /// nothing when the gain is not identified here.
  void WriteBack(const ParameterStore& solved, ParameterStore& parameters) const;
};

/// Declares that sub-problem `part` uses actuator `actuator`'s input; `part.problem` must
/// exist. With options.gains the gain block "<chain><actuator>.gain" (its value in
/// `parameters`, or 1) is added to part.blocks and freed, after a check that the data can
/// determine it: DegenerateDataError naming the actuator when its input never moves (the same
/// value, e.g. 0, in every row).
ActuatorInput TakeActuatorInput(SubProblem& part, const ParameterStore& parameters,
                                const MeasurementSet& data, std::string_view chain, int actuator,
                                const CalibrationOptions& options);

}  // namespace pkmcal
