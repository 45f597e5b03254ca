#pragma once
// The 3-RPS as a pkmcal Mechanism: closure equations (3 point-in-leg-plane, 3 leg-length),
// a branch-correct initial guess for forward kinematics, and its inverse kinematics. Three
// degrees of freedom, like the 3-PRS: alpha, beta, z are independent, gamma, x, y parasitic.

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/mechanisms/rps3/rps3_geometry.h"

namespace pkmcal::rps3 {

inline constexpr const char* kMechanismName = "3-RPS";
/// The default half-range of the leg inputs for simulation grids (m): every configuration of a
/// grid over +-45 mm is reachable, the platform tilts up to ~0.48 rad and the closure Jacobian
/// stays far from singular (tests/mechanisms/rps3_test.cpp).
inline constexpr double kDefaultInputRange = 0.045;

class Rps3Mechanism final : public Mechanism {
 public:
  explicit Rps3Mechanism(const Rps3Geometry& geometry) : geometry_(geometry) {}

  const Rps3Geometry& geometry() const { return geometry_; }

  std::string name() const override { return kMechanismName; }
  int num_actuators() const override { return 3; }
  /// c_i = n_i.(R s_i + p - A_i) and c_{3+i} = |R s_i + p - A_i| - (L_i + q_i).
  void EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians = {}) const override;
  /// Each spherical joint placed in its leg's plane at leg length L_i + q_i as if the platform
  /// were level, then the rigid fit (Kabsch) of the s_i to those points: legs up, platform up.
  Pose InitialGuess(const Eigen::VectorXd& inputs) const override;
  /// Every leg reaches upward from its base joint, (S_i - A_i).up > 0, and the platform faces
  /// up; "up" is BaseNormal, so the test does not depend on how {S} is turned.
  bool InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const override;
  std::vector<std::string> IndependentCoordinates() const override;
  Eigen::VectorXd IndependentCoordinatesOf(const Pose& pose) const override;
  std::optional<Pose> CompletePose(const Eigen::VectorXd& independent,
                                   std::string* why) const override;
  InverseKinematicsResult InverseKinematics(const Pose& pose) const override;
  void WriteIdentified(ModelWriter& identified) const override;
  std::unique_ptr<Mechanism> ReExpressed(const Pose& base_frame,
                                         const Pose& tool_frame) const override;
  std::unique_ptr<Mechanism> Perturbed(double scale, RandomStream& random) const override;
  /// The staged plan (rps3_calibration.h).
  std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(
      std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const override;
  std::unique_ptr<Mechanism> WithParameters(const ParameterStore& parameters) const override;
  /// Per limb "limb<i>.n" (S2), ".A" (R^3), ".s" (R^3), ".L": 27 tangent parameters. A is free
  /// in all three directions: its component along n is the leg plane's offset d = n.A, which
  /// the plane residual sees directly, so no direction is null (the 3-PRS needs its Q kept in
  /// the plane only because it carries d separately).
  std::unique_ptr<ParameterStore> Parameters() const override;
  Eigen::MatrixXd ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                           const Pose& pose) const override;
  /// Mean distance of the spherical joints from the tool frame's w axis.
  double PlatformRadius() const override;
  /// Mean distance of the base joints from the base frame's z axis.
  double BaseRadius() const override;

 private:
  Rps3Geometry geometry_;
};

/// The registry entry of the 3-RPS.
MechanismType Rps3MechanismType();

}  // namespace pkmcal::rps3
