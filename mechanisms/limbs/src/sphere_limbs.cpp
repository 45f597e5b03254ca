#include "pkmcal/mechanisms/limbs/sphere_limbs.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal::limbs {
namespace {

Eigen::Vector3d Vee(const Eigen::Matrix3d& m) {
  return {m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)};
}

Eigen::Vector4d Quaternion(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() *= -1.0;
  return {q.w(), q.x(), q.y(), q.z()};
}

}  // namespace

int LimbCount(const SphereLimbDeclaration& declaration) {
  return declaration.motion == PlatformMotion::kTranslation ? 3 : 6;
}

Eigen::Vector3d LimbCentre(CentrePath path, const SphereLimb& limb, double q) {
  if (path == CentrePath::kLine) return limb.point + q * limb.direction;
  if (path == CentrePath::kGrowing) return limb.point;
  const Eigen::Vector3d& n = limb.direction;
  const Eigen::Vector3d& c = limb.crank;
  return limb.point + std::cos(q) * c + std::sin(q) * n.cross(c) +
         (1.0 - std::cos(q)) * n.dot(c) * n;
}

Eigen::Vector3d LimbCentreRate(CentrePath path, const SphereLimb& limb, double q) {
  if (path == CentrePath::kLine) return limb.direction;
  if (path == CentrePath::kGrowing) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d& n = limb.direction;
  const Eigen::Vector3d& c = limb.crank;
  return -std::sin(q) * c + std::cos(q) * n.cross(c) + std::sin(q) * n.dot(c) * n;
}

std::vector<std::string> LimbKeys(CentrePath path) {
  if (path == CentrePath::kLine) return {"C", "a", "e", "L"};
  if (path == CentrePath::kGrowing) return {"A", "e", "L"};
  return {"A", "axis", "c", "e", "L"};
}

SphereLimbGeometry ReadSphereLimbGeometry(const SphereLimbDeclaration& declaration,
                                          const ModelNode& node, bool rotation_optional) {
  const CentrePath path = declaration.path;
  SphereLimbGeometry geometry;
  if (declaration.motion == PlatformMotion::kFull) {
    if (node.Has("platform_rotation")) {
      node.Child("platform_rotation")
          .Fail(fmt::format("the platform of the {} turns: it has no constant rotation",
                            declaration.name));
    }
  } else if (node.Has("platform_rotation") || !rotation_optional) {
    const ModelNode q = node.Child("platform_rotation");
    if (!q.IsArray() || q.Size() != 4) q.Fail("expected a quaternion [w, x, y, z]");
    const Eigen::Vector4d v(q.Element(0).AsNumber(), q.Element(1).AsNumber(),
                            q.Element(2).AsNumber(), q.Element(3).AsNumber());
    if (!(std::abs(v.norm() - 1.0) <= 1e-6)) {
      q.Fail(fmt::format("must be a unit quaternion, has norm {:.9g}", v.norm()));
    }
    geometry.R0 = Eigen::Quaterniond(v[0], v[1], v[2], v[3]).normalized().toRotationMatrix();
  }
  const int count = LimbCount(declaration);
  const ModelNode limbs = node.Child(declaration.chain + "s");
  if (static_cast<int>(limbs.Size()) != count) {
    limbs.Fail(fmt::format("expected {} {}s, found {}", count, declaration.chain, limbs.Size()));
  }
  const std::vector<std::string> keys = LimbKeys(path);
  for (int k = 0; k < count; ++k) {
    const ModelNode limb_node = limbs.Element(k);
    SphereLimb limb;
    limb.point = limb_node.Vector3(keys[0]);
    if (path != CentrePath::kGrowing) limb.direction = limb_node.UnitVector3(keys[1]);
    if (path == CentrePath::kCircle) {
      limb.crank = limb_node.Vector3("c");
      if (!(limb.crank.norm() > 1e-9)) limb_node.Child("c").Fail("the crank vector is zero");
      if (!(std::abs(limb.crank.dot(limb.direction)) <= 1e-9)) {
        limb_node.Child("c").Fail(
            fmt::format("must be perpendicular to axis, has {:.3g} m along it",
                        limb.crank.dot(limb.direction)));
      }
    }
    limb.e = limb_node.Vector3("e");
    limb.L = limb_node.PositiveNumber("L");
    geometry.limbs.push_back(limb);
  }
  if (declaration.motion == PlatformMotion::kFull) {
    // The base and platform normals fix the working assembly mode; collinear joints have none.
    const auto& l = geometry.limbs;
    if (!((LimbCentre(path, l[2], 0.0) - LimbCentre(path, l[0], 0.0))
              .cross(LimbCentre(path, l[4], 0.0) - LimbCentre(path, l[0], 0.0))
              .norm() > 1e-9)) {
      limbs.Fail("the centres at input 0 of limbs 1, 3, 5 are collinear: the base has no plane");
    }
    if (!((l[2].e - l[0].e).cross(l[4].e - l[0].e).norm() > 1e-9)) {
      limbs.Fail("the platform joints e of limbs 1, 3, 5 are collinear: the platform has no plane");
    }
  }
  return geometry;
}

void WriteSphereLimbGeometry(const SphereLimbDeclaration& declaration,
                             const SphereLimbGeometry& geometry, ModelWriter& identified) {
  const CentrePath path = declaration.path;
  if (declaration.motion == PlatformMotion::kTranslation) {
    identified.Set("platform_rotation", Quaternion(geometry.R0));
  }
  const std::vector<std::string> keys = LimbKeys(path);
  for (const SphereLimb& limb : geometry.limbs) {
    ModelWriter node;
    node.Set(keys[0], limb.point);
    if (path != CentrePath::kGrowing) node.Set(keys[1], limb.direction);
    if (path == CentrePath::kCircle) node.Set("c", limb.crank);
    node.Set("e", limb.e);
    node.Set("L", limb.L);
    identified.Append(declaration.chain + "s", std::move(node));
  }
}

SphereLimbMechanism::SphereLimbMechanism(SphereLimbDeclaration declaration,
                                         SphereLimbGeometry geometry)
    : declaration_(std::move(declaration)), geometry_(std::move(geometry)) {
  base_normal_ = BaseNormal();
  if (!Translational()) {
    platform_normal_ = PlatformNormal();
    FindFullHome();
    return;
  }
  // The start: R0, the platform's joints centred on the centres at input 0, moved along the
  // base normal to the declared side by the height the arms' lengths leave.
  const CentrePath path = declaration_.path;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const SphereLimb& limb : geometry_.limbs) {
    mean += (LimbCentre(path, limb, 0.0) - geometry_.R0 * limb.e) / 3.0;
  }
  double height = 0.0;
  for (const SphereLimb& limb : geometry_.limbs) {
    Eigen::Vector3d w = LimbCentre(path, limb, 0.0) - geometry_.R0 * limb.e - mean;
    w -= w.dot(base_normal_) * base_normal_;
    height += std::sqrt(std::max(limb.L * limb.L - w.squaredNorm(), 0.0)) / 3.0;
  }
  home_.rotation = geometry_.R0;
  home_.position = mean + declaration_.platform_side * height * base_normal_;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
  const ForwardKinematicsResult fk = SolveForwardKinematics(*this, zero);
  if (!fk.converged()) return;
  home_ = fk.pose;
  if (const std::optional<Eigen::MatrixXd> J = ForwardKinematicsJacobian(*this, zero, home_)) {
    home_sensitivity_ = *J;
  }
}

void SphereLimbMechanism::FindFullHome() {
  // The platform level over the base (its normal along the base's), turned about the base
  // normal to the angle (every 10 degrees) where the arms fit best at input 0, lifted to the
  // declared side by the height the arms leave; then Newton at input 0 (as the 6-UPS). Frames
  // of reflectors may be turned arbitrarily against the joints: no orientation is assumed.
  const CentrePath path = declaration_.path;
  const double side = declaration_.platform_side;
  const int count = static_cast<int>(geometry_.limbs.size());
  const double n = count;
  Eigen::Vector3d base_centre = Eigen::Vector3d::Zero(), tool_centre = Eigen::Vector3d::Zero();
  for (const SphereLimb& limb : geometry_.limbs) {
    base_centre += LimbCentre(path, limb, 0.0) / n;
    tool_centre += limb.e / n;
  }
  const Eigen::Matrix3d level =
      Eigen::Quaterniond::FromTwoVectors(platform_normal_, base_normal_).toRotationMatrix();
  double best = std::numeric_limits<double>::infinity();
  for (int step = 0; step < 36; ++step) {
    Pose pose;
    pose.rotation =
        Eigen::AngleAxisd(WrapAngle(step * M_PI / 18.0), base_normal_).toRotationMatrix() * level;
    pose.position = base_centre - pose.rotation * tool_centre;
    double lift = 0.0, cost = 0.0;
    for (const SphereLimb& limb : geometry_.limbs) {
      const Eigen::Vector3d w = pose.Apply(limb.e) - LimbCentre(path, limb, 0.0);
      const double along = side * w.dot(base_normal_);
      const double across_squared = w.squaredNorm() - along * along;
      const double discriminant = limb.L * limb.L - across_squared;
      if (discriminant < 0.0) cost += std::pow(std::sqrt(across_squared) - limb.L, 2);
      lift += (-along + std::sqrt(std::max(discriminant, 0.0))) / n;
    }
    pose.position += side * lift * base_normal_;
    for (const SphereLimb& limb : geometry_.limbs) {
      cost += std::pow((pose.Apply(limb.e) - LimbCentre(path, limb, 0.0)).norm() - limb.L, 2);
    }
    if (cost < best) {
      best = cost;
      home_ = pose;
    }
  }
  // The class is final, so these calls reach this class's overrides; with the sensitivity
  // still zero, InitialGuess is the level pose.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(count);
  const ForwardKinematicsResult fk = SolveForwardKinematics(*this, zero);
  if (!fk.converged()) return;
  home_ = fk.pose;
  if (const std::optional<Eigen::MatrixXd> J = ForwardKinematicsJacobian(*this, zero, home_)) {
    home_sensitivity6_ = *J;
  }
}

Eigen::Vector3d SphereLimbMechanism::BaseNormal() const {
  const CentrePath path = declaration_.path;
  const auto& l = geometry_.limbs;
  const int second = Translational() ? 1 : 2, third = Translational() ? 2 : 4;
  const Eigen::Vector3d c1 = LimbCentre(path, l[0], 0.0), c2 = LimbCentre(path, l[second], 0.0),
                        c3 = LimbCentre(path, l[third], 0.0);
  const Eigen::Vector3d n = (c2 - c1).cross(c3 - c1);
  return n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
}

Eigen::Vector3d SphereLimbMechanism::PlatformNormal() const {
  const auto& l = geometry_.limbs;
  const Eigen::Vector3d n = (l[2].e - l[0].e).cross(l[4].e - l[0].e);
  return n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
}

void SphereLimbMechanism::EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose,
                                          Vector6d* c, const ClosureJacobians& jacobians) const {
  const int n = static_cast<int>(geometry_.limbs.size());
  if (jacobians.J_c_inputs) *jacobians.J_c_inputs = Eigen::MatrixXd::Zero(6, n);
  if (jacobians.J_c_pose) jacobians.J_c_pose->setZero();
  const bool growing = declaration_.path == CentrePath::kGrowing;
  for (int k = 0; k < n; ++k) {
    const SphereLimb& limb = geometry_.limbs[k];
    const Eigen::Vector3d Re = pose.rotation * limb.e;
    const Eigen::Vector3d w = Re + pose.position - LimbCentre(declaration_.path, limb, inputs[k]);
    const double length = w.norm();
    (*c)[k] = growing ? length - (limb.L + inputs[k]) : length - limb.L;
    const Eigen::Vector3d u = w / length;
    if (jacobians.J_c_pose) {
      jacobians.J_c_pose->block<1, 3>(k, 0) = u.transpose();
      jacobians.J_c_pose->block<1, 3>(k, 3) = Re.cross(u).transpose();
    }
    if (jacobians.J_c_inputs) {
      (*jacobians.J_c_inputs)(k, k) =
          growing ? -1.0 : -u.dot(LimbCentreRate(declaration_.path, limb, inputs[k]));
    }
  }
  if (!Translational()) return;
  // Orientation: vee(skew(S)), S = R R0^T; with R -> Exp(dtheta) R its derivative is
  // (tr(S) I - S) / 2.
  const Eigen::Matrix3d S = pose.rotation * geometry_.R0.transpose();
  c->tail<3>() = 0.5 * Vee(S);
  if (jacobians.J_c_pose) {
    jacobians.J_c_pose->block<3, 3>(3, 3) = 0.5 * (S.trace() * Eigen::Matrix3d::Identity() - S);
  }
}

Pose SphereLimbMechanism::InitialGuess(const Eigen::VectorXd& inputs) const {
  if (!Translational()) return RetractPose(home_, home_sensitivity6_ * inputs);
  return RetractPose(home_, home_sensitivity_ * inputs);
}

bool SphereLimbMechanism::InWorkingAssemblyMode(const Eigen::VectorXd& inputs,
                                                const Pose& pose) const {
  if (Translational()) {
    if (!(RotationAngleBetween(pose.rotation, geometry_.R0) < 1e-3)) return false;
  } else if (!((pose.rotation * platform_normal_).dot(base_normal_) > 0.0)) {
    return false;
  }
  for (int k = 0; k < static_cast<int>(geometry_.limbs.size()); ++k) {
    const SphereLimb& limb = geometry_.limbs[k];
    const Eigen::Vector3d centre = LimbCentre(declaration_.path, limb, inputs[k]);
    const Eigen::Vector3d arm = pose.Apply(limb.e) - centre;
    if (!(declaration_.platform_side * arm.dot(base_normal_) > 0.0)) return false;
    if (declaration_.path == CentrePath::kCircle) {
      const double elbow = limb.direction.dot((centre - limb.point).cross(arm));
      if (!(declaration_.elbow_sign * elbow > 0.0)) return false;
    }
  }
  return true;
}

std::vector<std::string> SphereLimbMechanism::IndependentCoordinates() const {
  if (!Translational()) return Mechanism::IndependentCoordinates();
  return {"x", "y", "z"};
}

Eigen::VectorXd SphereLimbMechanism::IndependentCoordinatesOf(const Pose& pose) const {
  if (!Translational()) return Mechanism::IndependentCoordinatesOf(pose);
  return pose.position;
}

std::optional<Pose> SphereLimbMechanism::CompletePose(const Eigen::VectorXd& independent,
                                                      std::string* why) const {
  if (!Translational()) return Mechanism::CompletePose(independent, why);
  if (independent.size() != 3) {
    if (why) *why = fmt::format("expected 3 independent coordinates, got {}", independent.size());
    return std::nullopt;
  }
  Pose pose;
  pose.rotation = geometry_.R0;
  pose.position = independent;
  return pose;
}

bool SphereLimbMechanism::LimbInput(int k, const Eigen::Vector3d& P, double* q,
                                    std::string* failure) const {
  const SphereLimb& limb = geometry_.limbs[k];
  const std::string& chain = declaration_.chain;
  if (declaration_.path == CentrePath::kGrowing) {
    // |P - A| = L + q, the leg reaching to the platform's side.
    const Eigen::Vector3d d = P - limb.point;
    if (!(declaration_.platform_side * d.dot(base_normal_) > 0.0)) {
      *failure = fmt::format(
          "{} {}: the platform joint is {:.3g} m on the wrong side of its base "
          "joint",
          chain, k + 1, std::abs(d.dot(base_normal_)));
      return false;
    }
    *q = d.norm() - limb.L;
    return true;
  }
  if (declaration_.path == CentrePath::kLine) {
    // |P - C - q a|^2 = L^2: q = a.d + side' sqrt((a.d)^2 - |d|^2 + L^2), d = P - C; the
    // centre is on the side of P opposite the platform's, along a or against it.
    const Eigen::Vector3d d = P - limb.point;
    const double ad = limb.direction.dot(d);
    const double discriminant = ad * ad - d.squaredNorm() + limb.L * limb.L;
    if (discriminant < 0.0) {
      *failure = fmt::format("{} {}: out of reach by {:.3g} m", chain, k + 1,
                             std::sqrt(d.squaredNorm() - ad * ad) - limb.L);
      return false;
    }
    const double sign =
        -declaration_.platform_side * (limb.direction.dot(base_normal_) >= 0.0 ? 1.0 : -1.0);
    *q = ad + sign * std::sqrt(discriminant);
    return true;
  }
  // |d - M(q) c|^2 = L^2, d = P - A: alpha cos q + beta sin q = kappa.
  const Eigen::Vector3d& n = limb.direction;
  const Eigen::Vector3d& c = limb.crank;
  const Eigen::Vector3d d = P - limb.point;
  const double gamma = d.dot(n) * n.dot(c);
  const double alpha = d.dot(c) - gamma, beta = d.dot(n.cross(c));
  const double kappa = 0.5 * (d.squaredNorm() + c.squaredNorm() - limb.L * limb.L) - gamma;
  const double rho = std::hypot(alpha, beta);
  if (!(rho > 0.0) || std::abs(kappa) > rho) {
    *failure = fmt::format("{} {}: out of reach (cos of the crank angle {:.6g})", chain, k + 1,
                           rho > 0.0 ? kappa / rho : kappa);
    return false;
  }
  const double phi = std::atan2(beta, alpha), delta = std::acos(kappa / rho);
  for (const double candidate : {WrapAngle(phi + delta), WrapAngle(phi - delta)}) {
    const Eigen::Vector3d centre = LimbCentre(CentrePath::kCircle, limb, candidate);
    const double elbow = n.dot((centre - limb.point).cross(P - centre));
    if (declaration_.elbow_sign * elbow > 0.0) {
      *q = candidate;
      return true;
    }
  }
  *failure = fmt::format("{} {}: no solution on the declared elbow branch", chain, k + 1);
  return false;
}

InverseKinematicsResult SphereLimbMechanism::InverseKinematics(const Pose& pose) const {
  InverseKinematicsResult result;
  if (Translational()) {
    const double turn = RotationAngleBetween(pose.rotation, geometry_.R0);
    if (!(turn <= 1e-6)) {
      result.failure = fmt::format(
          "the platform of the {} never turns: the pose's orientation is {:.3g} rad from the "
          "platform's R0 (tolerance 1e-6 rad)",
          declaration_.name, turn);
      return result;
    }
  }
  const int n = static_cast<int>(geometry_.limbs.size());
  result.inputs.resize(n);
  for (int k = 0; k < n; ++k) {
    if (!LimbInput(k, pose.Apply(geometry_.limbs[k].e), &result.inputs[k], &result.failure)) {
      return result;
    }
  }
  result.ok = true;
  return result;
}

void SphereLimbMechanism::WriteIdentified(ModelWriter& identified) const {
  WriteSphereLimbGeometry(declaration_, geometry_, identified);
}

std::unique_ptr<Mechanism> SphereLimbMechanism::ReExpressed(const Pose& base_frame,
                                                            const Pose& tool_frame) const {
  const Pose base_inverse = base_frame.Inverse();
  const Pose tool_inverse = tool_frame.Inverse();
  SphereLimbGeometry g = geometry_;
  g.R0 = base_frame.rotation.transpose() * geometry_.R0 * tool_frame.rotation;
  for (SphereLimb& limb : g.limbs) {
    limb.point = base_inverse.Apply(limb.point);
    limb.direction = base_frame.rotation.transpose() * limb.direction;
    limb.crank = base_frame.rotation.transpose() * limb.crank;
    limb.e = tool_inverse.Apply(limb.e);
  }
  return std::make_unique<SphereLimbMechanism>(declaration_, g);
}

std::unique_ptr<Mechanism> SphereLimbMechanism::Perturbed(double scale,
                                                          RandomStream& random) const {
  auto uniform = [&random](double size) { return random.Uniform(-size, size); };
  auto jitter = [&uniform](double size) {
    return Eigen::Vector3d(uniform(size), uniform(size), uniform(size));
  };
  SphereLimbGeometry g = geometry_;
  if (Translational()) g.R0 = ExpRotation(jitter(scale / 0.3 / 10.0)) * g.R0;
  for (SphereLimb& limb : g.limbs) {
    limb.point += jitter(scale);
    if (declaration_.path != CentrePath::kGrowing) {
      limb.direction = (limb.direction + jitter(scale / 0.3)).normalized();
    }
    if (declaration_.path == CentrePath::kCircle) {
      limb.crank += jitter(scale / 2);
      limb.crank -= limb.crank.dot(limb.direction) * limb.direction;
    }
    limb.e += jitter(scale / 2);
    limb.L += uniform(scale / 2);
  }
  return std::make_unique<SphereLimbMechanism>(declaration_, g);
}

double SphereLimbMechanism::PlatformRadius() const {
  const double n = static_cast<double>(geometry_.limbs.size());
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const SphereLimb& limb : geometry_.limbs) centre += limb.e / n;
  double sum = 0.0;
  for (const SphereLimb& limb : geometry_.limbs) sum += (limb.e - centre).norm() / n;
  return std::max(sum, 1e-3);
}

double SphereLimbMechanism::BaseRadius() const {
  const double n = static_cast<double>(geometry_.limbs.size());
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const SphereLimb& limb : geometry_.limbs) centre += limb.point / n;
  double sum = 0.0;
  for (const SphereLimb& limb : geometry_.limbs) {
    Eigen::Vector3d w = limb.point - centre;
    sum += (w - w.dot(base_normal_) * base_normal_).norm() / n;
  }
  return std::max(sum, 1e-3);
}

MechanismType SphereLimbMechanismType(
    const SphereLimbDeclaration& declaration, std::vector<std::string> design_keys,
    std::function<SphereLimbGeometry(const ModelNode& nominal)> read_design,
    std::function<void(ModelWriter& nominal)> write_default_nominal, double default_input_range) {
  MechanismType type;
  type.name = declaration.name;
  const int count = LimbCount(declaration);
  type.num_actuators = count;
  type.chain = declaration.chain;
  type.default_input_range = default_input_range;
  type.create = [declaration, design_keys, read_design](
                    const ModelNode& nominal, const std::optional<ModelNode>& identified) {
    if (identified) {
      return std::make_unique<SphereLimbMechanism>(
          declaration, ReadSphereLimbGeometry(declaration, *identified, false));
    }
    if (nominal.Has(declaration.chain + "s")) {
      for (const std::string& key : design_keys) {
        if (nominal.Has(key)) {
          nominal.Child(key).Fail(fmt::format(
              "the nominal block gives both the explicit geometry ({}s) and the symmetric "
              "design parameters; give one",
              declaration.chain));
        }
      }
      return std::make_unique<SphereLimbMechanism>(
          declaration, ReadSphereLimbGeometry(declaration, nominal, true));
    }
    return std::make_unique<SphereLimbMechanism>(declaration, read_design(nominal));
  };
  type.write_default_nominal = std::move(write_default_nominal);
  const JointType u = JointType::kUniversal;
  std::vector<JointType> joints;
  const JointType last =
      declaration.motion == PlatformMotion::kTranslation ? u : JointType::kSpherical;
  switch (declaration.path) {
    case CentrePath::kLine:
      joints = {JointType::kPrismatic, u, last};
      break;
    case CentrePath::kCircle:
      joints = {JointType::kRevolute, u, last};
      break;
    case CentrePath::kGrowing:
      joints = {u, JointType::kPrismatic, last};
      break;
  }
  type.topology.emplace(count);
  for (int k = 1; k <= count; ++k) {
    type.topology->AddSerialLimb(declaration.chain + " " + std::to_string(k), joints);
  }
  return type;
}

MechanismType SphereLimbMechanismType(
    const SphereLimbDeclaration& declaration, std::vector<std::string> design_keys,
    std::vector<double> defaults,
    std::function<SphereLimbGeometry(const std::vector<double>& design)> design_geometry,
    double default_input_range) {
  return SphereLimbMechanismType(
      declaration, design_keys,
      [design_keys, design_geometry](const ModelNode& nominal) {
        std::vector<double> design;
        for (const std::string& key : design_keys) design.push_back(nominal.PositiveNumber(key));
        return design_geometry(design);
      },
      [design_keys, defaults](ModelWriter& nominal) {
        for (size_t k = 0; k < design_keys.size(); ++k) nominal.Set(design_keys[k], defaults[k]);
      },
      default_input_range);
}

}  // namespace pkmcal::limbs
