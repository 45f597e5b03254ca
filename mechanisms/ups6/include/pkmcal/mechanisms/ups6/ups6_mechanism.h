#pragma once
// The 6-UPS (Stewart-Gough platform) as a pkmcal Mechanism: six leg-length closure equations,
// inverse kinematics in closed form, forward kinematics by the framework's Newton method from
// a first-order guess about the home pose. Six degrees of freedom: the default independent
// coordinates (x, y, z, alpha, beta, gamma) and CompletePose.

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/mechanisms/ups6/ups6_geometry.h"

namespace pkmcal::ups6 {

inline constexpr const char* kMechanismName = "6-UPS";
/// The default half-range of the leg inputs for simulation grids (m): every configuration of a
/// grid over +-20 mm is reachable and far from singular (tests/mechanisms/ups6_test.cpp).
inline constexpr double kDefaultInputRange = 0.02;

class Ups6Mechanism final : public Mechanism {
 public:
  /// Also finds the home pose (inputs 0, working assembly mode) and the forward kinematics'
  /// first-order sensitivity there, for InitialGuess.
  explicit Ups6Mechanism(const Ups6Geometry& geometry);

  const Ups6Geometry& geometry() const { return geometry_; }
  /// The assembled pose at inputs 0 (in the working mode, when forward kinematics found it).
  const Pose& home() const { return home_; }

  std::string name() const override { return kMechanismName; }
  int num_actuators() const override { return 6; }
  /// c_k = |R b_k + p - a_k| - (L_k + q_k), k = 1..6.
  void EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians = {}) const override;
  /// The home pose moved by the first-order change of forward kinematics with the inputs:
  /// RetractPose(home, dT/dq q), dT/dq by implicit differentiation of the closure at home.
  Pose InitialGuess(const Eigen::VectorXd& inputs) const override;
  /// Every leg reaches upward from its base joint, (R b_k + p - a_k).up > 0, and the platform
  /// faces up; "up" is BaseNormal, so the test does not depend on how {S} is turned.
  bool InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const override;
  /// q_k = |R b_k + p - a_k| - L_k; fails, naming the leg, when a leg would reach downward.
  InverseKinematicsResult InverseKinematics(const Pose& pose) const override;
  void WriteIdentified(ModelWriter& identified) const override;
  std::unique_ptr<Mechanism> ReExpressed(const Pose& base_frame,
                                         const Pose& tool_frame) const override;
  std::unique_ptr<Mechanism> Perturbed(double scale, RandomStream& random) const override;
  /// One stage, each leg on its own (ups6_calibration.h).
  std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(
      std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const override;
  std::unique_ptr<Mechanism> WithParameters(const ParameterStore& parameters) const override;
  /// Per leg "leg<k>.a" (R^3), ".b" (R^3), ".L": 42 tangent parameters, none null when the
  /// poses vary in all six degrees of freedom.
  std::unique_ptr<ParameterStore> Parameters() const override;
  Eigen::MatrixXd ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                           const Pose& pose) const override;
  /// Mean distance of the platform joints from the tool frame's w axis.
  double PlatformRadius() const override;
  /// Mean distance of the base joints from the base frame's z axis.
  double BaseRadius() const override;

 private:
  Ups6Geometry geometry_;
  Eigen::Vector3d base_up_, platform_up_;
  Pose home_;
  Eigen::Matrix<double, 6, 6> home_sensitivity_ = Eigen::Matrix<double, 6, 6>::Zero();
};

/// The registry entry of the 6-UPS.
MechanismType Ups6MechanismType();

}  // namespace pkmcal::ups6
