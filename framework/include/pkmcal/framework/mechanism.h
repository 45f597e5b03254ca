#pragma once
// A mechanism: the immutable description of one machine's kinematics (nominal or identified
// geometry), as a mechanism plugin provides it to the framework.
//
// The framework needs from a mechanism its closure equations and a branch-correct starting
// pose; from these it solves forward kinematics (forward_kinematics.h). Inverse kinematics
// is the mechanism's own. A mechanism with fewer than 6 degrees of freedom also says which
// pose coordinates are independent and computes the dependent ones (parasitic motion).

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pkmcal/framework/model_writer.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/random_stream.h"

namespace pkmcal {

class CalibrationPlan;
class ParameterStore;
struct MeasurementSet;

/// What a calibration identifies, beyond the mechanism's own stages.
struct CalibrationOptions {
  /// Adds the mechanism's joint refinement stage, if it declares one (`calibrate` sets it
  /// unless `--seed-only`).
  bool refine = false;
  /// Identifies every actuator's gain in the stages that identify its limb (`calibrate
  /// --gains`; actuator_gains.h). Without it the gains stay as the model gives them.
  bool gains = false;
};

/// Nullable outputs of Mechanism::EvaluateClosure, Ceres style: a null pointer is not wanted.
struct ClosureJacobians {
  Matrix6d* J_c_pose = nullptr;           ///< d(closure)/d(pose delta), see RetractPose
  Eigen::MatrixXd* J_c_inputs = nullptr;  ///< d(closure)/d(q), 6 x num_actuators
};

/// The outcome of an inverse-kinematics request.
struct InverseKinematicsResult {
  bool ok = false;
  Eigen::VectorXd inputs;  ///< q1..qN when ok
  std::string failure;     ///< why not, when !ok (names the limb)
};

class Mechanism {
 public:
  virtual ~Mechanism() = default;

  /// The registered name, as in model files ("3-PRS").
  virtual std::string name() const = 0;
  virtual int num_actuators() const = 0;

  /// The six closure equations c(q, T), zero exactly when the platform pose T is assembled
  /// at inputs q; each in metres. `jacobians` (optional) receives their derivatives.
  virtual void EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                               const ClosureJacobians& jacobians = {}) const = 0;

  /// A starting pose for Newton from which it converges to the working assembly mode.
  virtual Pose InitialGuess(const Eigen::VectorXd& inputs) const = 0;

  /// Whether an assembled pose is in the working assembly mode (e.g. links reach upward).
  virtual bool InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const;

  /// Names of the independent pose coordinates, e.g. {"alpha", "beta", "z"} for the 3-PRS;
  /// the six {"x", "y", "z", "alpha", "beta", "gamma"} for a 6-DOF mechanism.
  virtual std::vector<std::string> IndependentCoordinates() const;
  /// The independent coordinates of a pose, in the order of IndependentCoordinates().
  virtual Eigen::VectorXd IndependentCoordinatesOf(const Pose& pose) const;
  /// The pose with the given independent coordinates that satisfies the mechanism's
  /// constraints (the parasitic motion), or nothing with `why` set.
  virtual std::optional<Pose> CompletePose(const Eigen::VectorXd& independent,
                                           std::string* why) const;

  /// Inputs that put the platform at `pose`, which must satisfy the constraints (see
  /// CompletePose).
  virtual InverseKinematicsResult InverseKinematics(const Pose& pose) const = 0;

  /// Writes the geometry in the mechanism's `identified` schema (contract section 2).
  virtual void WriteIdentified(ModelWriter& identified) const = 0;

  /// The same physical machine described in other frames: `base_frame` is the new {S} given
  /// in the current {S}, `tool_frame` the new {T} given in the current {T}. Poses T of the
  /// old description become base_frame^-1 T tool_frame.
  virtual std::unique_ptr<Mechanism> ReExpressed(const Pose& base_frame,
                                                 const Pose& tool_frame) const = 0;

  /// A machine whose every geometric parameter differs from this one's by a manufacturing
  /// error of about `scale` metres (angles about scale / 0.3 rad), drawn from `random`.
  virtual std::unique_ptr<Mechanism> Perturbed(double scale, RandomStream& random) const = 0;

  /// The staged identification plan that calibrates this kind of machine from `data`,
  /// starting from this machine's geometry. The default says the mechanism has none.
  virtual std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(
      std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const;
  /// The machine whose geometry is the plan's identified parameters.
  virtual std::unique_ptr<Mechanism> WithParameters(const ParameterStore& parameters) const;

  /// The machine's whole geometry as named parameter blocks, on manifolds fit for identifying
  /// all of them at once (the `simultaneous` and `full-pose` methods): WithParameters of it
  /// gives back this machine. The default says the mechanism has none.
  virtual std::unique_ptr<ParameterStore> Parameters() const;
  /// d(closure)/d(parameters) at inputs q and pose T: 6 rows, one column per ambient
  /// coordinate of the blocks of Parameters(), in their order. With the pose Jacobian of
  /// EvaluateClosure it gives forward kinematics' sensitivity to the geometry by implicit
  /// differentiation: dT/dtheta = -J_c_pose^-1 J_c_theta.
  virtual Eigen::MatrixXd ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                                   const Pose& pose) const;

  /// Typical radii of the platform and base (m): where a simulator puts the reflectors.
  virtual double PlatformRadius() const = 0;
  virtual double BaseRadius() const = 0;
};

}  // namespace pkmcal
