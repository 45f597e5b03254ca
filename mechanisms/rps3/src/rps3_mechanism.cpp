#include "pkmcal/mechanisms/rps3/rps3_mechanism.h"

#include <algorithm>
#include <cmath>

#include "pkmcal/framework/explicit_nominal.h"
#include "pkmcal/framework/manifold.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/mechanisms/rps3/rps3_calibration.h"
#include "pkmcal/mechanisms/rps3/rps3_inverse_kinematics.h"

namespace pkmcal::rps3 {

void Rps3Mechanism::EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                                    const ClosureJacobians& jacobians) const {
  if (jacobians.J_c_pose) jacobians.J_c_pose->setZero();
  if (jacobians.J_c_inputs) jacobians.J_c_inputs->setZero(6, 3);
  for (int i = 0; i < 3; ++i) {
    const Rps3Limb& limb = geometry_.limbs[i];
    const Eigen::Vector3d Rs = pose.rotation * limb.s;
    const Eigen::Vector3d leg = Rs + pose.position - limb.A;
    const double length = leg.norm();
    // With the pose delta [dp; dtheta]: d(joint) = dp + dtheta x Rs.
    (*c)[i] = limb.n.dot(leg);
    (*c)[3 + i] = length - (limb.L + inputs[i]);
    if (jacobians.J_c_pose) {
      const Eigen::Vector3d direction = leg / length;
      jacobians.J_c_pose->block<1, 3>(i, 0) = limb.n.transpose();
      jacobians.J_c_pose->block<1, 3>(i, 3) = Rs.cross(limb.n).transpose();
      jacobians.J_c_pose->block<1, 3>(3 + i, 0) = direction.transpose();
      jacobians.J_c_pose->block<1, 3>(3 + i, 3) = Rs.cross(direction).transpose();
    }
    if (jacobians.J_c_inputs) (*jacobians.J_c_inputs)(3 + i, i) = -1.0;
  }
}

Pose Rps3Mechanism::InitialGuess(const Eigen::VectorXd& inputs) const {
  const Eigen::Vector3d up = BaseNormal(geometry_);
  const Eigen::Vector3d platform_up = PlatformNormal(geometry_);
  Eigen::Matrix3d base_points, tool_points;
  for (int i = 0; i < 3; ++i) {
    base_points.col(i) = geometry_.limbs[i].A;
    tool_points.col(i) = geometry_.limbs[i].s;
  }
  const Eigen::Vector3d base_centre = base_points.rowwise().mean();
  const Eigen::Vector3d tool_centre = tool_points.rowwise().mean();
  // Where each spherical joint would be if the platform were level: in the leg's plane, in
  // from the base joint by the radial gap between base and platform joints, up by the rest of
  // the leg.
  Eigen::Matrix3d joints;
  for (int i = 0; i < 3; ++i) {
    const Rps3Limb& limb = geometry_.limbs[i];
    const Eigen::Vector3d plane_up = (up - up.dot(limb.n) * limb.n).normalized();
    Eigen::Vector3d inward = limb.n.cross(plane_up);
    if (inward.dot(limb.A - base_centre) > 0.0) inward = -inward;
    const Eigen::Vector3d base_arm = limb.A - base_centre;
    const Eigen::Vector3d tool_arm = limb.s - tool_centre;
    const double leg = std::max(limb.L + inputs[i], 1e-6);
    const double gap = std::clamp((base_arm - base_arm.dot(up) * up).norm() -
                                      (tool_arm - tool_arm.dot(platform_up) * platform_up).norm(),
                                  -0.99 * leg, 0.99 * leg);
    joints.col(i) = limb.A + gap * inward + std::sqrt(leg * leg - gap * gap) * plane_up;
  }
  // The rigid fit of s_i onto those points (Kabsch): the rotation is the polar factor of the
  // cross-covariance.
  const Eigen::Vector3d joints_centre = joints.rowwise().mean();
  const Eigen::Matrix3d covariance =
      (joints.colwise() - joints_centre) * (tool_points.colwise() - tool_centre).transpose();
  Pose guess;
  guess.rotation = NearestRotation(covariance);
  guess.position = joints_centre - guess.rotation * tool_centre;
  return guess;
}

bool Rps3Mechanism::InWorkingAssemblyMode(const Eigen::VectorXd&, const Pose& pose) const {
  const Eigen::Vector3d up = BaseNormal(geometry_);
  if (!((pose.rotation * PlatformNormal(geometry_)).dot(up) > 0.0)) return false;
  for (const Rps3Limb& limb : geometry_.limbs) {
    if (!((pose.Apply(limb.s) - limb.A).dot(up) > 0.0)) return false;
  }
  return true;
}

std::vector<std::string> Rps3Mechanism::IndependentCoordinates() const {
  return {"alpha", "beta", "z"};
}

Eigen::VectorXd Rps3Mechanism::IndependentCoordinatesOf(const Pose& pose) const {
  const EulerUVW angles = EulerUVWFromRotation(pose.rotation);
  return Eigen::Vector3d(angles[0], angles[1], pose.position.z());
}

std::optional<Pose> Rps3Mechanism::CompletePose(const Eigen::VectorXd& independent,
                                                std::string* why) const {
  if (independent.size() != 3) {
    if (why) *why = "the 3-RPS takes the three independent coordinates alpha, beta, z";
    return std::nullopt;
  }
  return ParasiticMotion(geometry_, independent[0], independent[1], independent[2], why);
}

InverseKinematicsResult Rps3Mechanism::InverseKinematics(const Pose& pose) const {
  return LegInputs(geometry_, pose);
}

void Rps3Mechanism::WriteIdentified(ModelWriter& identified) const {
  WriteGeometry(geometry_, identified);
}

std::unique_ptr<Mechanism> Rps3Mechanism::ReExpressed(const Pose& base_frame,
                                                      const Pose& tool_frame) const {
  return std::make_unique<Rps3Mechanism>(ReExpressGeometry(geometry_, base_frame, tool_frame));
}

std::unique_ptr<Mechanism> Rps3Mechanism::Perturbed(double scale, RandomStream& random) const {
  return std::make_unique<Rps3Mechanism>(PerturbGeometry(geometry_, scale, random));
}

std::unique_ptr<CalibrationPlan> Rps3Mechanism::MakeCalibrationPlan(
    std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const {
  return MakeRps3CalibrationPlan(geometry_, std::move(data), options);
}

std::unique_ptr<Mechanism> Rps3Mechanism::WithParameters(const ParameterStore& parameters) const {
  return std::make_unique<Rps3Mechanism>(GeometryFromParameters(parameters));
}

std::unique_ptr<ParameterStore> Rps3Mechanism::Parameters() const {
  auto store = std::make_unique<ParameterStore>();
  for (int i = 0; i < 3; ++i) {
    const Rps3Limb& limb = geometry_.limbs[i];
    const std::string prefix = "limb" + std::to_string(i + 1) + ".";
    store->AddUnitVector(prefix + "n", limb.n);
    store->AddEuclidean(prefix + "A", limb.A);
    store->AddEuclidean(prefix + "s", limb.s);
    store->AddScalar(prefix + "L", limb.L);
  }
  return store;
}

Eigen::MatrixXd Rps3Mechanism::ClosureParameterJacobian(const Eigen::VectorXd& /*inputs*/,
                                                        const Pose& pose) const {
  // Columns per limb: n (3), A (3), s (3), L (1) = 10, limbs in order.
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 30);
  for (int i = 0; i < 3; ++i) {
    const Rps3Limb& limb = geometry_.limbs[i];
    const int c = 10 * i;
    const Eigen::Vector3d leg = pose.Apply(limb.s) - limb.A;
    // Plane residual n.(R s + p - A).
    J.block<1, 3>(i, c) = leg.transpose();
    J.block<1, 3>(i, c + 3) = -limb.n.transpose();
    J.block<1, 3>(i, c + 6) = limb.n.transpose() * pose.rotation;
    // Leg residual |R s + p - A| - (L + q).
    const Eigen::RowVector3d direction = leg.transpose() / leg.norm();
    J.block<1, 3>(3 + i, c + 3) = -direction;
    J.block<1, 3>(3 + i, c + 6) = direction * pose.rotation;
    J(3 + i, c + 9) = -1.0;
  }
  return J;
}

double Rps3Mechanism::PlatformRadius() const {
  double sum = 0.0;
  for (const Rps3Limb& limb : geometry_.limbs) sum += limb.s.head<2>().norm();
  return sum / 3.0;
}

double Rps3Mechanism::BaseRadius() const {
  double sum = 0.0;
  for (const Rps3Limb& limb : geometry_.limbs) sum += limb.A.head<2>().norm();
  return sum / 3.0;
}

MechanismType Rps3MechanismType() {
  MechanismType type;
  type.name = kMechanismName;
  type.num_actuators = 3;
  type.default_input_range = kDefaultInputRange;
  type.create = [](const ModelNode& nominal, const std::optional<ModelNode>& identified) {
    // The design geometry: explicit (nominal.limbs, the identified schema) or symmetric.
    const Rps3Geometry design =
        HasExplicitGeometry(nominal, "limbs", {"base_radius", "platform_radius", "home_leg_length"})
            ? ReadGeometry(nominal)
            : NominalGeometry(ReadDesign(nominal));
    const Rps3Geometry geometry = identified ? ReadGeometry(*identified) : design;
    return std::make_unique<Rps3Mechanism>(geometry);
  };
  type.write_default_nominal = [](ModelWriter& nominal) { WriteDesign(Rps3Design{}, nominal); };
  // Base, 3 legs of two bodies each, platform; per limb R (1), P (1), S (3):
  // M = 6 (8 - 1 - 9) + 3 (1 + 1 + 3) = 3.
  type.topology.emplace(3);
  for (int i = 1; i <= 3; ++i) {
    type.topology->AddSerialLimb(
        "limb " + std::to_string(i),
        {JointType::kRevolute, JointType::kPrismatic, JointType::kSpherical});
  }
  return type;
}

}  // namespace pkmcal::rps3
