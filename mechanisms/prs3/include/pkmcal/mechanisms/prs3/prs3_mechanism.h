#pragma once
// The 3-PRS as a pkmcal Mechanism: closure equations (3 point-on-plane, 3 link-length),
// a branch-correct initial guess for forward kinematics, and its inverse kinematics.

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/mechanisms/prs3/prs3_geometry.h"

namespace pkmcal::prs3 {

inline constexpr const char* kMechanismName = "3-PRS";

class Prs3Mechanism final : public Mechanism {
 public:
  explicit Prs3Mechanism(const Prs3Geometry& geometry) : geometry_(geometry) {}

  const Prs3Geometry& geometry() const { return geometry_; }

  std::string name() const override { return kMechanismName; }
  int num_actuators() const override { return 3; }
  /// c_i = n_i.(R s_i + p) - d_i (Eq. 17) and c_{3+i} = |R s_i + p - Q_i - q_i qhat_i| - l_i.
  void EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians = {}) const override;
  /// Each spherical joint placed above its slider as if the platform were level, then the
  /// rigid fit (Kabsch) of the s_i to those points: links up, platform up.
  Pose InitialGuess(const Eigen::VectorXd& inputs) const override;
  /// Every link reaches upward from its slider: (S_i - R_i).qhat_i > 0.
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
  /// The seed's two-step plan (prs3_calibration.h).
  std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(
      std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const override;
  std::unique_ptr<Mechanism> WithParameters(const ParameterStore& parameters) const override;
  /// Per limb "limb<i>.n" (S2), ".d", ".s", ".Q" and ".qhat" (kept in the limb plane:
  /// PointInPlane, DirectionInPlane), ".l": 30 tangent parameters.
  std::unique_ptr<ParameterStore> Parameters() const override;
  Eigen::MatrixXd ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                           const Pose& pose) const override;
  /// Mean distance of the spherical joints from the tool frame's w axis.
  double PlatformRadius() const override;
  /// Mean distance of the sliders' revolute points from the base frame's z axis.
  double BaseRadius() const override;

 private:
  Prs3Geometry geometry_;
};

/// The registry entry of the 3-PRS.
MechanismType Prs3MechanismType();

}  // namespace pkmcal::prs3
