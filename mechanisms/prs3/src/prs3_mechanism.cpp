#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"

#include <cmath>

#include "pkmcal/framework/explicit_nominal.h"
#include "pkmcal/framework/manifold.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/mechanisms/prs3/prs3_calibration.h"
#include "pkmcal/mechanisms/prs3/prs3_inverse_kinematics.h"

namespace pkmcal::prs3 {

void Prs3Mechanism::EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                                    const ClosureJacobians& jacobians) const {
  if (jacobians.J_c_pose) jacobians.J_c_pose->setZero();
  if (jacobians.J_c_inputs) jacobians.J_c_inputs->setZero(6, 3);
  for (int i = 0; i < 3; ++i) {
    const Prs3Limb& limb = geometry_.limbs[i];
    const Eigen::Vector3d Rs = pose.rotation * limb.s;
    const Eigen::Vector3d joint = Rs + pose.position;
    // Point on plane (Eq. 17). With the pose delta [dp; dtheta]: d(joint) = dp + dtheta x Rs.
    (*c)[i] = limb.n.dot(joint) - limb.d;
    // Link length: the joint on the sphere of radius l about the slider point.
    const Eigen::Vector3d link = joint - limb.Q - inputs[i] * limb.qhat;
    const double length = link.norm();
    (*c)[3 + i] = length - limb.l;
    if (jacobians.J_c_pose) {
      const Eigen::Vector3d direction = link / length;
      jacobians.J_c_pose->block<1, 3>(i, 0) = limb.n.transpose();
      jacobians.J_c_pose->block<1, 3>(i, 3) = Rs.cross(limb.n).transpose();
      jacobians.J_c_pose->block<1, 3>(3 + i, 0) = direction.transpose();
      jacobians.J_c_pose->block<1, 3>(3 + i, 3) = Rs.cross(direction).transpose();
    }
    if (jacobians.J_c_inputs) {
      (*jacobians.J_c_inputs)(3 + i, i) = -limb.qhat.dot(link) / length;
    }
  }
}

Pose Prs3Mechanism::InitialGuess(const Eigen::VectorXd& inputs) const {
  // Where each spherical joint would be if the platform were level: offset from its slider
  // towards the centre by the design's radial gap, and up by the rest of the link.
  Eigen::Matrix3d joints, tool_points;
  for (int i = 0; i < 3; ++i) {
    const Prs3Limb& limb = geometry_.limbs[i];
    const Eigen::Vector3d slider = limb.Q + inputs[i] * limb.qhat;
    Eigen::Vector3d inward = limb.n.cross(limb.qhat).normalized();
    const Eigen::Vector3d radial = limb.Q - limb.qhat.dot(limb.Q) * limb.qhat;
    if (inward.dot(radial) > 0) inward = -inward;
    const double gap =
        std::clamp(radial.norm() - limb.s.head<2>().norm(), -0.99 * limb.l, 0.99 * limb.l);
    joints.col(i) = slider + gap * inward + std::sqrt(limb.l * limb.l - gap * gap) * limb.qhat;
    tool_points.col(i) = limb.s;
  }
  // The rigid fit of s_i onto those points (Kabsch): the rotation is the polar factor of the
  // cross-covariance.
  const Eigen::Vector3d joints_centroid = joints.rowwise().mean();
  const Eigen::Vector3d tool_centroid = tool_points.rowwise().mean();
  const Eigen::Matrix3d covariance =
      (joints.colwise() - joints_centroid) * (tool_points.colwise() - tool_centroid).transpose();
  Pose guess;
  guess.rotation = NearestRotation(covariance);
  guess.position = joints_centroid - guess.rotation * tool_centroid;
  return guess;
}

bool Prs3Mechanism::InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const {
  for (int i = 0; i < 3; ++i) {
    const Prs3Limb& limb = geometry_.limbs[i];
    const Eigen::Vector3d link = pose.Apply(limb.s) - limb.Q - inputs[i] * limb.qhat;
    if (!(link.dot(limb.qhat) > 0.0)) return false;
  }
  return true;
}

std::vector<std::string> Prs3Mechanism::IndependentCoordinates() const {
  return {"alpha", "beta", "z"};
}

Eigen::VectorXd Prs3Mechanism::IndependentCoordinatesOf(const Pose& pose) const {
  const EulerUVW angles = EulerUVWFromRotation(pose.rotation);
  return Eigen::Vector3d(angles[0], angles[1], pose.position.z());
}

std::optional<Pose> Prs3Mechanism::CompletePose(const Eigen::VectorXd& independent,
                                                std::string* why) const {
  if (independent.size() != 3) {
    if (why) *why = "the 3-PRS takes the three independent coordinates alpha, beta, z";
    return std::nullopt;
  }
  return ParasiticMotion(geometry_, independent[0], independent[1], independent[2], why);
}

InverseKinematicsResult Prs3Mechanism::InverseKinematics(const Pose& pose) const {
  return SliderInputs(geometry_, pose);
}

void Prs3Mechanism::WriteIdentified(ModelWriter& identified) const {
  WriteGeometry(geometry_, identified);
}

std::unique_ptr<Mechanism> Prs3Mechanism::ReExpressed(const Pose& base_frame,
                                                      const Pose& tool_frame) const {
  return std::make_unique<Prs3Mechanism>(ReExpressGeometry(geometry_, base_frame, tool_frame));
}

std::unique_ptr<Mechanism> Prs3Mechanism::Perturbed(double scale, RandomStream& random) const {
  return std::make_unique<Prs3Mechanism>(PerturbGeometry(geometry_, scale, random));
}

std::unique_ptr<CalibrationPlan> Prs3Mechanism::MakeCalibrationPlan(
    std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const {
  return MakePrs3CalibrationPlan(geometry_, std::move(data), options);
}

std::unique_ptr<Mechanism> Prs3Mechanism::WithParameters(const ParameterStore& parameters) const {
  return std::make_unique<Prs3Mechanism>(GeometryFromParameters(parameters));
}

std::unique_ptr<ParameterStore> Prs3Mechanism::Parameters() const {
  auto store = std::make_unique<ParameterStore>();
  for (int i = 0; i < 3; ++i) {
    const Prs3Limb& limb = geometry_.limbs[i];
    const std::string prefix = "limb" + std::to_string(i + 1) + ".";
    store->AddUnitVector(prefix + "n", limb.n);
    store->AddScalar(prefix + "d", limb.d);
    store->AddEuclidean(prefix + "s", limb.s);
    store->Add({prefix + "Q", limb.Q, std::make_shared<PointInPlaneManifold>(limb.n), {}, {}});
    store->Add(
        {prefix + "qhat", limb.qhat, std::make_shared<DirectionInPlaneManifold>(limb.n), {}, {}});
    store->AddScalar(prefix + "l", limb.l);
  }
  return store;
}

Eigen::MatrixXd Prs3Mechanism::ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                                        const Pose& pose) const {
  // Columns per limb: n (3), d (1), s (3), Q (3), qhat (3), l (1) = 14, limbs in order.
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 42);
  for (int i = 0; i < 3; ++i) {
    const Prs3Limb& limb = geometry_.limbs[i];
    const int c = 14 * i;
    const Eigen::Vector3d joint = pose.Apply(limb.s);
    // Plane residual n.(R s + p) - d.
    J.block<1, 3>(i, c) = joint.transpose();
    J(i, c + 3) = -1.0;
    J.block<1, 3>(i, c + 4) = limb.n.transpose() * pose.rotation;
    // Link residual |R s + p - Q - q qhat| - l.
    const Eigen::Vector3d link = joint - limb.Q - inputs[i] * limb.qhat;
    const Eigen::RowVector3d direction = link.transpose() / link.norm();
    J.block<1, 3>(3 + i, c + 4) = direction * pose.rotation;
    J.block<1, 3>(3 + i, c + 7) = -direction;
    J.block<1, 3>(3 + i, c + 10) = -inputs[i] * direction;
    J(3 + i, c + 13) = -1.0;
  }
  return J;
}

double Prs3Mechanism::PlatformRadius() const {
  double sum = 0.0;
  for (const Prs3Limb& limb : geometry_.limbs) sum += limb.s.head<2>().norm();
  return sum / 3.0;
}

double Prs3Mechanism::BaseRadius() const {
  double sum = 0.0;
  for (const Prs3Limb& limb : geometry_.limbs) sum += limb.Q.head<2>().norm();
  return sum / 3.0;
}

MechanismType Prs3MechanismType() {
  MechanismType type;
  type.name = kMechanismName;
  type.num_actuators = 3;
  type.default_input_range = 0.075;
  type.create = [](const ModelNode& nominal, const std::optional<ModelNode>& identified) {
    // The design geometry: explicit (nominal.limbs, the identified schema) or symmetric.
    const Prs3Geometry design =
        HasExplicitGeometry(nominal, "limbs",
                            {"base_radius", "platform_radius", "link_length", "home_height"})
            ? ReadGeometry(nominal)
            : NominalGeometry(ReadDesign(nominal));
    const Prs3Geometry geometry = identified ? ReadGeometry(*identified) : design;
    return std::make_unique<Prs3Mechanism>(geometry);
  };
  type.write_default_nominal = [](ModelWriter& nominal) { WriteDesign(Prs3Design{}, nominal); };
  // Base, 3 sliders, 3 links, platform; per limb P (1), R (1), S (3):
  // M = 6 (8 - 1 - 9) + 3 (1 + 1 + 3) = 3.
  type.topology.emplace(3);
  for (int i = 1; i <= 3; ++i) {
    type.topology->AddSerialLimb(
        "limb " + std::to_string(i),
        {JointType::kPrismatic, JointType::kRevolute, JointType::kSpherical});
  }
  return type;
}

}  // namespace pkmcal::prs3
