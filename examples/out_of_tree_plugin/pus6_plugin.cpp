// A pkmcal mechanism plugin, built against the installed package: the 6-PUS ("hexaslide"), a
// 6-DOF platform on six links of constant length whose lower ends slide on six rails. Leg k:
// an actuated slider on the rail {Q_k + q_k qhat_k} (P), a universal joint (U), the link, a
// spherical joint at s_k in {T} (S). Closure: |R s_k + p - Q_k - q_k qhat_k| = l_k, which is
// the framework's PointOnSlidingSphere constraint.
//
// Nominal: vertical rails through a_k = base_radius [cos b_k, sin b_k, 0] (input 0 puts the U
// joint there), platform joints platform_radius [cos t_k, sin t_k, 0] in {T}, zig-zag as in the
// 6-UPS: with m = 120deg floor((k-1)/2), b_k = m -+ base_half_angle and
// t_k = m -+ (60deg - platform_half_angle), minus for odd k, plus for even k.
// `identified`: {"legs": [{"Q": [3], "qhat": [3], "s": [3], "l": x}, x6]}.
#include <fmt/format.h>

#include <array>
#include <cmath>

#include "pkmcal/constraints/point_on_sphere.h"
#include "pkmcal/framework/actuator_gains.h"
#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/plan_building.h"
#include "pkmcal/framework/plugin_api.h"
#include "pkmcal/framework/rotation.h"

namespace pus6 {
using namespace pkmcal;
using Eigen::Vector3d;

struct Leg {
  Vector3d Q, qhat, s;  // rail point at input 0 and unit direction in {S}; joint in {T}
  double l = 0.0;       // link length
};
using Legs = std::array<Leg, 6>;

std::string Block(int k, const char* role) { return ChainBlockName("leg", k + 1, role); }
std::vector<std::string> LegBlocks(int k) {
  return {Block(k, "s"), Block(k, "Q"), Block(k, "qhat"), Block(k, "l")};
}

Legs NominalLegs(const ModelNode& nominal) {
  const double rb = nominal.PositiveNumber("base_radius");
  const double rp = nominal.PositiveNumber("platform_radius");
  const double hb = nominal.Number("base_half_angle"), hp = nominal.Number("platform_half_angle");
  const double l = nominal.PositiveNumber("leg_length");
  Legs legs;
  for (int k = 0; k < 6; ++k) {
    const double sign = k % 2 == 0 ? -1.0 : 1.0, m = (k / 2) * 2.0 * M_PI / 3.0;
    const double beta = m + sign * hb, tau = m + sign * (M_PI / 3.0 - hp);
    legs[k] = {rb * Vector3d(std::cos(beta), std::sin(beta), 0.0), Vector3d::UnitZ(),
               rp * Vector3d(std::cos(tau), std::sin(tau), 0.0), l};
    if (!(l > (legs[k].Q - legs[k].s).norm())) {
      nominal.Child("leg_length").Fail("too short to reach from the rails to the platform");
    }
  }
  return legs;
}

class Pus6 final : public Mechanism {
 public:
  explicit Pus6(const Legs& legs) : legs_(legs) {}

  std::string name() const override { return "6-PUS"; }
  int num_actuators() const override { return 6; }

  void EvaluateClosure(const Eigen::VectorXd& q, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians) const override {
    if (jacobians.J_c_inputs) jacobians.J_c_inputs->setZero(6, 6);
    for (int k = 0; k < 6; ++k) {
      const Vector3d Rs = pose.rotation * legs_[k].s;
      const Vector3d e = Rs + pose.position - legs_[k].Q - q[k] * legs_[k].qhat;
      (*c)[k] = e.norm() - legs_[k].l;
      const Vector3d u = e.normalized();
      if (jacobians.J_c_pose) jacobians.J_c_pose->row(k) << u.transpose(), Rs.cross(u).transpose();
      if (jacobians.J_c_inputs) (*jacobians.J_c_inputs)(k, k) = -legs_[k].qhat.dot(u);
    }
  }

  // The platform level above the sliders, turned as the rail points are about their centroid
  // (a rigid fit, so any frames {S}, {T} work), at the height the links then need.
  Pose InitialGuess(const Eigen::VectorXd& q) const override {
    Vector3d up = Vector3d::Zero(), sliders = Vector3d::Zero(), joints = Vector3d::Zero();
    for (int k = 0; k < 6; ++k) {
      up += legs_[k].qhat / 6.0;
      sliders += Slider(k, q) / 6.0;
      joints += legs_[k].s / 6.0;
    }
    up.normalize();
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (int k = 0; k < 6; ++k) {
      const Vector3d radial = Slider(k, q) - sliders;
      covariance += (radial - radial.dot(up) * up) * (legs_[k].s - joints).transpose();
    }
    Pose guess;
    guess.rotation = NearestRotation(covariance);
    guess.position = sliders - guess.rotation * joints;
    double height = 0.0;  // mean over the legs of the rise that makes the link's length
    for (int k = 0; k < 6; ++k) {
      const Vector3d e = guess.Apply(legs_[k].s) - Slider(k, q);
      const double across = (e - e.dot(up) * up).squaredNorm();
      height += std::sqrt(std::max(0.0, legs_[k].l * legs_[k].l - across)) - e.dot(up);
    }
    guess.position += height / 6.0 * up;
    return guess;
  }

  // Every link reaches up from its slider.
  bool InWorkingAssemblyMode(const Eigen::VectorXd& q, const Pose& pose) const override {
    for (int k = 0; k < 6; ++k) {
      if (!((pose.Apply(legs_[k].s) - Slider(k, q)).dot(legs_[k].qhat) > 0.0)) return false;
    }
    return true;
  }

  // |e0 - q qhat| = l with e0 = R s + p - Q: q = qhat.e0 - sqrt((qhat.e0)^2 - |e0|^2 + l^2),
  // the root with the slider below the joint.
  InverseKinematicsResult InverseKinematics(const Pose& pose) const override {
    InverseKinematicsResult result;
    result.inputs.resize(6);
    for (int k = 0; k < 6; ++k) {
      const Vector3d e0 = pose.Apply(legs_[k].s) - legs_[k].Q;
      const double along = legs_[k].qhat.dot(e0);
      const double discriminant = along * along - e0.squaredNorm() + legs_[k].l * legs_[k].l;
      if (discriminant < 0.0) {
        result.failure = fmt::format("leg {}: the joint is {:.6g} m too far from the rail", k + 1,
                                     std::sqrt(e0.squaredNorm() - along * along) - legs_[k].l);
        return result;
      }
      result.inputs[k] = along - std::sqrt(discriminant);
    }
    result.ok = true;
    return result;
  }

  void WriteIdentified(ModelWriter& identified) const override {
    for (const Leg& leg : legs_) {
      ModelWriter node;
      node.Set("Q", leg.Q);
      node.Set("qhat", leg.qhat);
      node.Set("s", leg.s);
      node.Set("l", leg.l);
      identified.Append("legs", std::move(node));
    }
  }

  std::unique_ptr<Mechanism> ReExpressed(const Pose& base, const Pose& tool) const override {
    Legs legs = legs_;
    for (Leg& leg : legs) {
      leg.Q = base.Inverse().Apply(leg.Q);
      leg.qhat = base.rotation.transpose() * leg.qhat;
      leg.s = tool.Inverse().Apply(leg.s);
    }
    return std::make_unique<Pus6>(legs);
  }

  std::unique_ptr<Mechanism> Perturbed(double scale, RandomStream& random) const override {
    auto draw = [&](double size) {
      return Vector3d(random.Uniform(-size, size), random.Uniform(-size, size),
                      random.Uniform(-size, size));
    };
    Legs legs = legs_;
    for (Leg& leg : legs) {
      leg.Q += draw(scale);
      leg.qhat = (ExpRotation(draw(scale / 0.3)) * leg.qhat).normalized();
      leg.s += draw(scale / 2.0);
      leg.l += random.Uniform(-scale / 2.0, scale / 2.0);
    }
    return std::make_unique<Pus6>(legs);
  }

  // One stage, six independent sub-problems: each leg's rail, joint and link length from the
  // measured poses and its own input (PointOnSlidingSphere, 9 tangent parameters per leg).
  // TakeActuatorInput declares which input each leg's constraint uses: with --gains the
  // framework adds that actuator's gain as a free block the constraint reads last (10 tangent
  // parameters per leg); without, known gains are folded into the inputs.
  std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(
      std::shared_ptr<const MeasurementSet> data,
      const CalibrationOptions& options) const override {
    auto plan = std::make_unique<CalibrationPlan>();
    std::vector<std::string> blocks;
    for (int k = 0; k < 6; ++k) {
      plan->initial().AddEuclidean(Block(k, "s"), legs_[k].s);
      plan->initial().AddEuclidean(Block(k, "Q"), legs_[k].Q);
      plan->initial().AddUnitVector(Block(k, "qhat"), legs_[k].qhat);
      plan->initial().AddScalar(Block(k, "l"), legs_[k].l);
      for (const std::string& name : LegBlocks(k)) blocks.push_back(name);
    }
    // With --gains the stage identifies the six gains too.
    const std::vector<std::string> produced = WithGainBlocks(blocks, "leg", 6, options);
    auto build = [data, options](const ParameterStore& parameters) {
      std::vector<SubProblem> parts(6);
      for (int k = 0; k < 6; ++k) {
        SubProblem& part = parts[k];
        part.label = fmt::format("leg {}", k + 1);
        part.limb = k + 1;
        const std::vector<std::string> names = LegBlocks(k);
        for (const std::string& name : names) part.blocks->Add(parameters.Get(name));
        part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
        const ActuatorInput input =
            TakeActuatorInput(part, parameters, *data, "leg", k + 1, options);
        part.problem->AddTermOnBlocks(std::make_shared<PointOnSlidingSphere>(
                                          MeasuredPoses(*data), input.inputs, input.with_gain()),
                                      input.Blocks(part, BlocksNamed(*part.blocks, names)));
        for (const std::string& name : names) part.problem->SetFree(name);
        part.write_back = [names, input](const ParameterStore& solved, ParameterStore& out) {
          for (const std::string& name : names) out.Put(solved.Get(name));
          input.WriteBack(solved, out);
        };
      }
      return parts;
    };
    plan->AddStage({"legs", {}, blocks, produced, build});
    return plan;
  }

  std::unique_ptr<Mechanism> WithParameters(const ParameterStore& parameters) const override {
    Legs legs;
    for (int k = 0; k < 6; ++k) {
      legs[k].s = Vector3Value(parameters, Block(k, "s"));
      legs[k].Q = Vector3Value(parameters, Block(k, "Q"));
      legs[k].qhat = Vector3Value(parameters, Block(k, "qhat")).normalized();
      legs[k].l = ScalarValue(parameters, Block(k, "l"));
    }
    return std::make_unique<Pus6>(legs);
  }

  double PlatformRadius() const override { return legs_[0].s.head<2>().norm(); }
  double BaseRadius() const override { return legs_[0].Q.head<2>().norm(); }

 private:
  Vector3d Slider(int k, const Eigen::VectorXd& q) const {
    return legs_[k].Q + q[k] * legs_[k].qhat;
  }

  Legs legs_;
};

MechanismType Pus6Type() {
  MechanismType type;
  type.name = "6-PUS";
  type.num_actuators = 6;
  type.chain = "leg";  // files' "legs", blocks "leg1.gain"...
  type.default_input_range = 0.05;
  type.create = [](const ModelNode& nominal, const std::optional<ModelNode>& identified) {
    Legs legs = NominalLegs(nominal);
    if (identified) {
      const ModelNode list = identified->Child("legs");
      if (list.Size() != 6) list.Fail(fmt::format("the 6-PUS has 6 legs, found {}", list.Size()));
      for (int k = 0; k < 6; ++k) {
        const ModelNode leg = list.Element(k);
        legs[k] = {leg.Vector3("Q"), leg.Vector3("qhat").normalized(), leg.Vector3("s"),
                   leg.Number("l")};
      }
    }
    return std::make_unique<Pus6>(legs);
  };
  type.write_default_nominal = [](ModelWriter& nominal) {
    nominal.Set("base_radius", 0.5);
    nominal.Set("base_half_angle", 0.2618);
    nominal.Set("platform_radius", 0.3);
    nominal.Set("platform_half_angle", 0.2618);
    nominal.Set("leg_length", 0.5);
  };
  // Per leg a slider and a link: P (1), U (2), S (3). M = 6 (14 - 1 - 18) + 6 (1 + 2 + 3) = 6.
  type.topology.emplace(6);
  for (int k = 1; k <= 6; ++k) {
    type.topology->AddSerialLimb(
        fmt::format("leg {}", k),
        {JointType::kPrismatic, JointType::kUniversal, JointType::kSpherical});
  }
  return type;
}

}  // namespace pus6

PKMCAL_REGISTER_MECHANISM_PLUGIN(pus6::Pus6Type);
