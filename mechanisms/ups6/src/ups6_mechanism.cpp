#include "pkmcal/mechanisms/ups6/ups6_mechanism.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "pkmcal/framework/explicit_nominal.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/mechanisms/ups6/ups6_calibration.h"

namespace pkmcal::ups6 {
namespace {

// The platform level (its normal along the base's) with the given orientation, lifted along
// `up` to where the legs' lengths at inputs 0 fit best; `cost` receives the sum of squared
// leg-length errors (with legs too short to reach counted by how much they miss).
Pose LevelPose(const Ups6Geometry& geometry, const Eigen::Matrix3d& rotation,
               const Eigen::Vector3d& up, double* cost) {
  Eigen::Vector3d base_centre = Eigen::Vector3d::Zero(), tool_centre = Eigen::Vector3d::Zero();
  for (const Ups6Leg& leg : geometry.legs) {
    base_centre += leg.a / 6.0;
    tool_centre += leg.b / 6.0;
  }
  Pose pose;
  pose.rotation = rotation;
  pose.position = base_centre - rotation * tool_centre;
  double lift = 0.0, miss = 0.0;
  for (const Ups6Leg& leg : geometry.legs) {
    const Eigen::Vector3d w = pose.Apply(leg.b) - leg.a;
    const double vertical = w.dot(up);
    const double horizontal_squared = w.squaredNorm() - vertical * vertical;
    const double discriminant = leg.L * leg.L - horizontal_squared;
    if (discriminant < 0.0) miss += std::pow(std::sqrt(horizontal_squared) - leg.L, 2);
    lift += (-vertical + std::sqrt(std::max(discriminant, 0.0))) / 6.0;
  }
  pose.position += lift * up;
  *cost = miss;
  for (const Ups6Leg& leg : geometry.legs) {
    *cost += std::pow((pose.Apply(leg.b) - leg.a).norm() - leg.L, 2);
  }
  return pose;
}

}  // namespace

Ups6Mechanism::Ups6Mechanism(const Ups6Geometry& geometry)
    : geometry_(geometry), base_up_(BaseNormal(geometry)), platform_up_(PlatformNormal(geometry)) {
  // The home pose: the platform level over the base, turned about the base normal to the
  // angle (searched every 10 degrees) where the legs fit best; then Newton at inputs 0. Frames
  // of reflectors may be turned arbitrarily against the joints, so no orientation is assumed.
  const Eigen::Matrix3d level =
      Eigen::Quaterniond::FromTwoVectors(platform_up_, base_up_).toRotationMatrix();
  double best = std::numeric_limits<double>::infinity();
  for (int step = 0; step < 36; ++step) {
    const double twist = WrapAngle(step * M_PI / 18.0);
    double cost = 0.0;
    const Pose candidate = LevelPose(
        geometry_, Eigen::AngleAxisd(twist, base_up_).toRotationMatrix() * level, base_up_, &cost);
    if (cost < best) {
      best = cost;
      home_ = candidate;
    }
  }
  // The class is final, so these calls reach this class's overrides; with the sensitivity
  // still zero, InitialGuess is the level pose.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  const ForwardKinematicsResult fk = SolveForwardKinematics(*this, zero);
  if (!fk.converged()) return;
  home_ = fk.pose;
  if (const std::optional<Eigen::MatrixXd> J = ForwardKinematicsJacobian(*this, zero, home_)) {
    home_sensitivity_ = *J;
  }
}

void Ups6Mechanism::EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                                    const ClosureJacobians& jacobians) const {
  if (jacobians.J_c_inputs) *jacobians.J_c_inputs = -Eigen::MatrixXd::Identity(6, 6);
  for (int k = 0; k < 6; ++k) {
    const Ups6Leg& leg = geometry_.legs[k];
    const Eigen::Vector3d Rb = pose.rotation * leg.b;
    const Eigen::Vector3d w = Rb + pose.position - leg.a;
    const double length = w.norm();
    (*c)[k] = length - (leg.L + inputs[k]);
    if (jacobians.J_c_pose) {
      // With the pose delta [dp; dtheta]: d(joint) = dp + dtheta x Rb.
      const Eigen::Vector3d direction = w / length;
      jacobians.J_c_pose->block<1, 3>(k, 0) = direction.transpose();
      jacobians.J_c_pose->block<1, 3>(k, 3) = Rb.cross(direction).transpose();
    }
  }
}

Pose Ups6Mechanism::InitialGuess(const Eigen::VectorXd& inputs) const {
  return RetractPose(home_, home_sensitivity_ * inputs);
}

bool Ups6Mechanism::InWorkingAssemblyMode(const Eigen::VectorXd&, const Pose& pose) const {
  if (!((pose.rotation * platform_up_).dot(base_up_) > 0.0)) return false;
  for (const Ups6Leg& leg : geometry_.legs) {
    if (!((pose.Apply(leg.b) - leg.a).dot(base_up_) > 0.0)) return false;
  }
  return true;
}

InverseKinematicsResult Ups6Mechanism::InverseKinematics(const Pose& pose) const {
  InverseKinematicsResult result;
  result.inputs.resize(6);
  for (int k = 0; k < 6; ++k) {
    const Ups6Leg& leg = geometry_.legs[k];
    const Eigen::Vector3d w = pose.Apply(leg.b) - leg.a;
    if (!(w.dot(base_up_) > 0.0)) {
      result.failure = fmt::format(
          "leg {}: the platform joint is {:.3g} m below its base joint: the legs reach upward",
          k + 1, -w.dot(base_up_));
      return result;
    }
    result.inputs[k] = w.norm() - leg.L;
  }
  result.ok = true;
  return result;
}

void Ups6Mechanism::WriteIdentified(ModelWriter& identified) const {
  WriteGeometry(geometry_, identified);
}

std::unique_ptr<Mechanism> Ups6Mechanism::ReExpressed(const Pose& base_frame,
                                                      const Pose& tool_frame) const {
  return std::make_unique<Ups6Mechanism>(ReExpressGeometry(geometry_, base_frame, tool_frame));
}

std::unique_ptr<Mechanism> Ups6Mechanism::Perturbed(double scale, RandomStream& random) const {
  return std::make_unique<Ups6Mechanism>(PerturbGeometry(geometry_, scale, random));
}

std::unique_ptr<CalibrationPlan> Ups6Mechanism::MakeCalibrationPlan(
    std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const {
  return MakeUps6CalibrationPlan(geometry_, std::move(data), options);
}

std::unique_ptr<Mechanism> Ups6Mechanism::WithParameters(const ParameterStore& parameters) const {
  return std::make_unique<Ups6Mechanism>(GeometryFromParameters(parameters));
}

std::unique_ptr<ParameterStore> Ups6Mechanism::Parameters() const {
  auto store = std::make_unique<ParameterStore>();
  for (int k = 0; k < 6; ++k) {
    const Ups6Leg& leg = geometry_.legs[k];
    const std::string prefix = "leg" + std::to_string(k + 1) + ".";
    store->AddEuclidean(prefix + "a", leg.a);
    store->AddEuclidean(prefix + "b", leg.b);
    store->AddScalar(prefix + "L", leg.L);
  }
  return store;
}

Eigen::MatrixXd Ups6Mechanism::ClosureParameterJacobian(const Eigen::VectorXd& /*inputs*/,
                                                        const Pose& pose) const {
  // Columns per leg: a (3), b (3), L (1) = 7, legs in order.
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 42);
  for (int k = 0; k < 6; ++k) {
    const Ups6Leg& leg = geometry_.legs[k];
    const Eigen::Vector3d w = pose.Apply(leg.b) - leg.a;
    const Eigen::RowVector3d direction = w.transpose() / w.norm();
    J.block<1, 3>(k, 7 * k) = -direction;
    J.block<1, 3>(k, 7 * k + 3) = direction * pose.rotation;
    J(k, 7 * k + 6) = -1.0;
  }
  return J;
}

double Ups6Mechanism::PlatformRadius() const {
  double sum = 0.0;
  for (const Ups6Leg& leg : geometry_.legs) sum += leg.b.head<2>().norm();
  return sum / 6.0;
}

double Ups6Mechanism::BaseRadius() const {
  double sum = 0.0;
  for (const Ups6Leg& leg : geometry_.legs) sum += leg.a.head<2>().norm();
  return sum / 6.0;
}

MechanismType Ups6MechanismType() {
  MechanismType type;
  type.name = kMechanismName;
  type.num_actuators = 6;
  type.chain = "leg";
  type.default_input_range = kDefaultInputRange;
  type.create = [](const ModelNode& nominal, const std::optional<ModelNode>& identified) {
    // The design geometry: explicit (nominal.legs, the identified schema) or symmetric.
    const Ups6Geometry design =
        HasExplicitGeometry(nominal, "legs",
                            {"base_radius", "base_half_angle", "platform_radius",
                             "platform_half_angle", "home_height"})
            ? ReadGeometry(nominal)
            : NominalGeometry(ReadDesign(nominal));
    const Ups6Geometry geometry = identified ? ReadGeometry(*identified) : design;
    return std::make_unique<Ups6Mechanism>(geometry);
  };
  type.write_default_nominal = [](ModelWriter& nominal) { WriteDesign(Ups6Design{}, nominal); };
  // Base, 6 legs of two bodies each, platform; per leg U (2), P (1), S (3), no idle freedom:
  // M = 6 (14 - 1 - 18) + 6 (2 + 1 + 3) = 6.
  type.topology.emplace(6);
  for (int k = 1; k <= 6; ++k) {
    type.topology->AddSerialLimb(
        "leg " + std::to_string(k),
        {JointType::kUniversal, JointType::kPrismatic, JointType::kSpherical});
  }
  return type;
}

}  // namespace pkmcal::ups6
