#include "pkmcal/mechanisms/limbs/sphere_limbs.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>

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

Eigen::Vector3d LimbCentre(CentrePath path, const SphereLimb& limb, double q) {
  if (path == CentrePath::kLine) return limb.point + q * limb.direction;
  const Eigen::Vector3d& n = limb.direction;
  const Eigen::Vector3d& c = limb.crank;
  return limb.point + std::cos(q) * c + std::sin(q) * n.cross(c) +
         (1.0 - std::cos(q)) * n.dot(c) * n;
}

Eigen::Vector3d LimbCentreRate(CentrePath path, const SphereLimb& limb, double q) {
  if (path == CentrePath::kLine) return limb.direction;
  const Eigen::Vector3d& n = limb.direction;
  const Eigen::Vector3d& c = limb.crank;
  return -std::sin(q) * c + std::cos(q) * n.cross(c) + std::sin(q) * n.dot(c) * n;
}

std::vector<std::string> LimbKeys(CentrePath path) {
  if (path == CentrePath::kLine) return {"C", "a", "e", "L"};
  return {"A", "axis", "c", "e", "L"};
}

SphereLimbGeometry ReadSphereLimbGeometry(CentrePath path, const ModelNode& node,
                                          bool rotation_optional) {
  SphereLimbGeometry geometry;
  if (node.Has("platform_rotation") || !rotation_optional) {
    const ModelNode q = node.Child("platform_rotation");
    if (!q.IsArray() || q.Size() != 4) q.Fail("expected a quaternion [w, x, y, z]");
    const Eigen::Vector4d v(q.Element(0).AsNumber(), q.Element(1).AsNumber(),
                            q.Element(2).AsNumber(), q.Element(3).AsNumber());
    if (!(std::abs(v.norm() - 1.0) <= 1e-6)) {
      q.Fail(fmt::format("must be a unit quaternion, has norm {:.9g}", v.norm()));
    }
    geometry.R0 = Eigen::Quaterniond(v[0], v[1], v[2], v[3]).normalized().toRotationMatrix();
  }
  const ModelNode limbs = node.Child("limbs");
  if (limbs.Size() != 3) limbs.Fail(fmt::format("expected 3 limbs, found {}", limbs.Size()));
  const std::vector<std::string> keys = LimbKeys(path);
  for (int k = 0; k < 3; ++k) {
    const ModelNode limb_node = limbs.Element(k);
    SphereLimb limb;
    limb.point = limb_node.Vector3(keys[0]);
    limb.direction = limb_node.UnitVector3(keys[1]);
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
  return geometry;
}

void WriteSphereLimbGeometry(CentrePath path, const SphereLimbGeometry& geometry,
                             ModelWriter& identified) {
  identified.Set("platform_rotation", Quaternion(geometry.R0));
  const std::vector<std::string> keys = LimbKeys(path);
  for (const SphereLimb& limb : geometry.limbs) {
    ModelWriter node;
    node.Set(keys[0], limb.point);
    node.Set(keys[1], limb.direction);
    if (path == CentrePath::kCircle) node.Set("c", limb.crank);
    node.Set("e", limb.e);
    node.Set("L", limb.L);
    identified.Append("limbs", std::move(node));
  }
}

SphereLimbMechanism::SphereLimbMechanism(SphereLimbDeclaration declaration,
                                         SphereLimbGeometry geometry)
    : declaration_(std::move(declaration)), geometry_(std::move(geometry)) {
  base_normal_ = BaseNormal();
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

Eigen::Vector3d SphereLimbMechanism::BaseNormal() const {
  const CentrePath path = declaration_.path;
  const auto& l = geometry_.limbs;
  const Eigen::Vector3d c1 = LimbCentre(path, l[0], 0.0), c2 = LimbCentre(path, l[1], 0.0),
                        c3 = LimbCentre(path, l[2], 0.0);
  const Eigen::Vector3d n = (c2 - c1).cross(c3 - c1);
  return n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
}

void SphereLimbMechanism::EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose,
                                          Vector6d* c, const ClosureJacobians& jacobians) const {
  if (jacobians.J_c_inputs) *jacobians.J_c_inputs = Eigen::MatrixXd::Zero(6, 3);
  if (jacobians.J_c_pose) jacobians.J_c_pose->setZero();
  for (int k = 0; k < 3; ++k) {
    const SphereLimb& limb = geometry_.limbs[k];
    const Eigen::Vector3d Re = pose.rotation * limb.e;
    const Eigen::Vector3d w = Re + pose.position - LimbCentre(declaration_.path, limb, inputs[k]);
    const double length = w.norm();
    (*c)[k] = length - limb.L;
    const Eigen::Vector3d u = w / length;
    if (jacobians.J_c_pose) {
      jacobians.J_c_pose->block<1, 3>(k, 0) = u.transpose();
      jacobians.J_c_pose->block<1, 3>(k, 3) = Re.cross(u).transpose();
    }
    if (jacobians.J_c_inputs) {
      (*jacobians.J_c_inputs)(k, k) = -u.dot(LimbCentreRate(declaration_.path, limb, inputs[k]));
    }
  }
  // Orientation: vee(skew(S)), S = R R0^T; with R -> Exp(dtheta) R its derivative is
  // (tr(S) I - S) / 2.
  const Eigen::Matrix3d S = pose.rotation * geometry_.R0.transpose();
  c->tail<3>() = 0.5 * Vee(S);
  if (jacobians.J_c_pose) {
    jacobians.J_c_pose->block<3, 3>(3, 3) = 0.5 * (S.trace() * Eigen::Matrix3d::Identity() - S);
  }
}

Pose SphereLimbMechanism::InitialGuess(const Eigen::VectorXd& inputs) const {
  return RetractPose(home_, home_sensitivity_ * inputs);
}

bool SphereLimbMechanism::InWorkingAssemblyMode(const Eigen::VectorXd& inputs,
                                                const Pose& pose) const {
  if (!(RotationAngleBetween(pose.rotation, geometry_.R0) < 1e-3)) return false;
  for (int k = 0; k < 3; ++k) {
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

Eigen::VectorXd SphereLimbMechanism::IndependentCoordinatesOf(const Pose& pose) const {
  return pose.position;
}

std::optional<Pose> SphereLimbMechanism::CompletePose(const Eigen::VectorXd& independent,
                                                      std::string* why) const {
  if (independent.size() != 3) {
    if (why) *why = fmt::format("expected 3 independent coordinates, got {}", independent.size());
    return std::nullopt;
  }
  Pose pose;
  pose.rotation = geometry_.R0;
  pose.position = independent;
  return pose;
}

InverseKinematicsResult SphereLimbMechanism::InverseKinematics(const Pose& pose) const {
  InverseKinematicsResult result;
  const double turn = RotationAngleBetween(pose.rotation, geometry_.R0);
  if (!(turn <= 1e-6)) {
    result.failure = fmt::format(
        "the platform of the {} never turns: the pose's orientation is {:.3g} rad from the "
        "platform's R0 (tolerance 1e-6 rad)",
        declaration_.name, turn);
    return result;
  }
  result.inputs.resize(3);
  for (int k = 0; k < 3; ++k) {
    const SphereLimb& limb = geometry_.limbs[k];
    const Eigen::Vector3d P = pose.Apply(limb.e);
    if (declaration_.path == CentrePath::kLine) {
      // |P - C - q a|^2 = L^2: q = a.d + side' sqrt((a.d)^2 - |d|^2 + L^2), d = P - C; the
      // centre is on the side of P opposite the platform's, along a or against it.
      const Eigen::Vector3d d = P - limb.point;
      const double ad = limb.direction.dot(d);
      const double discriminant = ad * ad - d.squaredNorm() + limb.L * limb.L;
      if (discriminant < 0.0) {
        result.failure = fmt::format("limb {}: out of reach by {:.3g} m", k + 1,
                                     std::sqrt(d.squaredNorm() - ad * ad) - limb.L);
        return result;
      }
      const double sign =
          -declaration_.platform_side * (limb.direction.dot(base_normal_) >= 0.0 ? 1.0 : -1.0);
      result.inputs[k] = ad + sign * std::sqrt(discriminant);
    } else {
      // |d - M(q) c|^2 = L^2, d = P - A: alpha cos q + beta sin q = kappa.
      const Eigen::Vector3d& n = limb.direction;
      const Eigen::Vector3d& c = limb.crank;
      const Eigen::Vector3d d = P - limb.point;
      const double gamma = d.dot(n) * n.dot(c);
      const double alpha = d.dot(c) - gamma, beta = d.dot(n.cross(c));
      const double kappa = 0.5 * (d.squaredNorm() + c.squaredNorm() - limb.L * limb.L) - gamma;
      const double rho = std::hypot(alpha, beta);
      if (!(rho > 0.0) || std::abs(kappa) > rho) {
        result.failure = fmt::format("limb {}: out of reach (cos of the crank angle {:.6g})", k + 1,
                                     rho > 0.0 ? kappa / rho : kappa);
        return result;
      }
      const double phi = std::atan2(beta, alpha), delta = std::acos(kappa / rho);
      bool found = false;
      for (const double q : {WrapAngle(phi + delta), WrapAngle(phi - delta)}) {
        const Eigen::Vector3d centre = LimbCentre(CentrePath::kCircle, limb, q);
        const double elbow = n.dot((centre - limb.point).cross(P - centre));
        if (declaration_.elbow_sign * elbow > 0.0) {
          result.inputs[k] = q;
          found = true;
          break;
        }
      }
      if (!found) {
        result.failure = fmt::format("limb {}: no solution on the declared elbow branch", k + 1);
        return result;
      }
    }
  }
  result.ok = true;
  return result;
}

void SphereLimbMechanism::WriteIdentified(ModelWriter& identified) const {
  WriteSphereLimbGeometry(declaration_.path, geometry_, identified);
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
  g.R0 = ExpRotation(jitter(scale / 0.3 / 10.0)) * g.R0;
  for (SphereLimb& limb : g.limbs) {
    limb.point += jitter(scale);
    limb.direction = (limb.direction + jitter(scale / 0.3)).normalized();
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
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const SphereLimb& limb : geometry_.limbs) centre += limb.e / 3.0;
  double sum = 0.0;
  for (const SphereLimb& limb : geometry_.limbs) sum += (limb.e - centre).norm() / 3.0;
  return std::max(sum, 1e-3);
}

double SphereLimbMechanism::BaseRadius() const {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const SphereLimb& limb : geometry_.limbs) centre += limb.point / 3.0;
  double sum = 0.0;
  for (const SphereLimb& limb : geometry_.limbs) {
    Eigen::Vector3d w = limb.point - centre;
    sum += (w - w.dot(base_normal_) * base_normal_).norm() / 3.0;
  }
  return std::max(sum, 1e-3);
}

MechanismType SphereLimbMechanismType(
    const SphereLimbDeclaration& declaration, std::vector<std::string> design_keys,
    std::vector<double> defaults,
    std::function<SphereLimbGeometry(const std::vector<double>& design)> design_geometry,
    double default_input_range) {
  MechanismType type;
  type.name = declaration.name;
  type.num_actuators = 3;
  type.chain = "limb";
  type.default_input_range = default_input_range;
  type.create = [declaration, design_keys, design_geometry](
                    const ModelNode& nominal, const std::optional<ModelNode>& identified) {
    if (identified) {
      return std::make_unique<SphereLimbMechanism>(
          declaration, ReadSphereLimbGeometry(declaration.path, *identified, false));
    }
    if (nominal.Has("limbs")) {
      for (const std::string& key : design_keys) {
        if (nominal.Has(key)) {
          nominal.Child(key).Fail(
              "the nominal block gives both the explicit geometry (limbs) and the symmetric "
              "design parameters; give one");
        }
      }
      return std::make_unique<SphereLimbMechanism>(
          declaration, ReadSphereLimbGeometry(declaration.path, nominal, true));
    }
    std::vector<double> design;
    for (const std::string& key : design_keys) design.push_back(nominal.PositiveNumber(key));
    return std::make_unique<SphereLimbMechanism>(declaration, design_geometry(design));
  };
  type.write_default_nominal = [design_keys, defaults](ModelWriter& nominal) {
    for (size_t k = 0; k < design_keys.size(); ++k) nominal.Set(design_keys[k], defaults[k]);
  };
  const JointType actuated =
      declaration.path == CentrePath::kLine ? JointType::kPrismatic : JointType::kRevolute;
  type.topology.emplace(3);
  for (int k = 1; k <= 3; ++k) {
    type.topology->AddSerialLimb("limb " + std::to_string(k),
                                 {actuated, JointType::kUniversal, JointType::kUniversal});
  }
  return type;
}

}  // namespace pkmcal::limbs
