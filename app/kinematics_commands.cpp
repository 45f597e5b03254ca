#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "command_support.h"
#include "commands.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal::app {
namespace {

nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  nlohmann::json array = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) array.push_back(v[i]);
  return array;
}

// Contract: a pose whose dependent coordinates differ from the mechanism's by more than this
// is refused.
constexpr double kReachTolerance = 1e-6;

}  // namespace

int RunForward(const MechanismRegistry& registry, const ForwardOptions& options) {
  const LoadedModel model = LoadModel(registry, options.model);
  const Eigen::VectorXd q =
      ParseNumberList(options.inputs, "--q", model.mechanism->num_actuators());
  const ForwardKinematicsResult fk = SolveForwardKinematics(*model.mechanism, q);
  const Eigen::Vector4d quaternion = QuaternionFromRotation(fk.pose.rotation);
  if (options.json) {
    nlohmann::json out = {{"converged", fk.converged()},
                          {"iterations", fk.iterations},
                          {"position", VectorJson(fk.pose.position)},
                          {"quaternion", VectorJson(quaternion)},
                          {"euler_uvw_rad", VectorJson(EulerUVWFromRotation(fk.pose.rotation))},
                          {"closure_residual_m", fk.residual_norm}};
    if (!fk.converged()) out["failure"] = fk.Describe();
    fmt::print("{}\n", out.dump());
  } else if (fk.converged()) {
    const EulerUVW euler = EulerUVWFromRotation(fk.pose.rotation);
    fmt::print("position [m]          {:.12f} {:.12f} {:.12f}\n", fk.pose.position.x(),
               fk.pose.position.y(), fk.pose.position.z());
    fmt::print("quaternion (w,x,y,z)  {:.12f} {:.12f} {:.12f} {:.12f}\n", quaternion[0],
               quaternion[1], quaternion[2], quaternion[3]);
    fmt::print("alpha, beta, gamma    {:.12f} {:.12f} {:.12f} rad\n", euler[0], euler[1], euler[2]);
    fmt::print("Newton iterations     {}\n", fk.iterations);
  }
  if (!fk.converged()) {
    throw Error(fmt::format("forward kinematics at q = {}: {}", options.inputs, fk.Describe()));
  }
  return 0;
}

int RunInverse(const MechanismRegistry& registry, const InverseOptions& options) {
  const LoadedModel model = LoadModel(registry, options.model);
  const Mechanism& mechanism = *model.mechanism;
  const std::vector<std::string> names = mechanism.IndependentCoordinates();
  Eigen::VectorXd independent;
  std::optional<Pose> given;
  if (!options.independent.empty()) {
    independent =
        ParseNumberList(options.independent, "--independent", static_cast<int>(names.size()));
  } else if (!options.abz.empty()) {
    if (names != std::vector<std::string>{"alpha", "beta", "z"}) {
      throw UsageError(
          fmt::format("--abz: the {} does not take alpha, beta, z as its "
                      "independent coordinates; give --pose",
                      mechanism.name()));
    }
    independent = ParseNumberList(options.abz, "--abz", 3);
  } else {
    const Eigen::VectorXd v = ParseNumberList(options.pose, "--pose", 7);
    const Eigen::Vector4d quaternion = v.tail<4>();
    if (!(std::abs(quaternion.norm() - 1.0) <= 1e-3)) {
      throw Error(fmt::format("--pose: the quaternion's norm {:.6g} is off 1 by more than 1e-3",
                              quaternion.norm()));
    }
    given = Pose{RotationFromQuaternion(quaternion), v.head<3>()};
    independent = mechanism.IndependentCoordinatesOf(*given);
  }
  std::string why;
  const std::optional<Pose> pose = mechanism.CompletePose(independent, &why);
  if (!pose) throw Error(fmt::format("the pose is not reachable: {}", why));
  if (given && names == std::vector<std::string>{"x", "y", "z"}) {
    // A platform that only translates: its orientation is the mechanism's.
    const double turn = RotationAngleBetween(given->rotation, pose->rotation);
    if (!(turn <= kReachTolerance)) {
      throw Error(fmt::format(
          "the pose is not reachable by the {}: its platform never turns, and the pose's "
          "orientation is {:.3g} rad from the platform's (tolerance {:g} rad)",
          mechanism.name(), turn, kReachTolerance));
    }
  }
  if (given) {
    // The given pose must agree with the parasitic motion the mechanism imposes.
    const Eigen::Vector3d dp = given->position - pose->position;
    const EulerUVW ea = EulerUVWFromRotation(given->rotation);
    const EulerUVW eb = EulerUVWFromRotation(pose->rotation);
    const char* labels[] = {"x", "y", "z", "alpha", "beta", "gamma"};
    const char* units[] = {"m", "m", "m", "rad", "rad", "rad"};
    double differences[6] = {dp.x(),
                             dp.y(),
                             dp.z(),
                             WrapAngle(ea[0] - eb[0]),
                             WrapAngle(ea[1] - eb[1]),
                             WrapAngle(ea[2] - eb[2])};
    std::string off;
    for (int k = 0; k < 6; ++k) {
      if (std::abs(differences[k]) > kReachTolerance) {
        off += fmt::format("{}{} by {:.3g} {}", off.empty() ? "" : ", ", labels[k], differences[k],
                           units[k]);
      }
    }
    if (!off.empty()) {
      throw Error(
          fmt::format("the pose is not reachable by the {}: it differs from the "
                      "mechanism's motion in {} (tolerance {:g})",
                      mechanism.name(), off, kReachTolerance));
    }
  }
  const InverseKinematicsResult ik = mechanism.InverseKinematics(*pose);
  if (!ik.ok) throw Error(fmt::format("inverse kinematics: {}", ik.failure));
  if (options.json) {
    nlohmann::json out = {{"q", VectorJson(ik.inputs)},
                          {"position", VectorJson(pose->position)},
                          {"quaternion", VectorJson(QuaternionFromRotation(pose->rotation))}};
    fmt::print("{}\n", out.dump());
  } else {
    for (Eigen::Index i = 0; i < ik.inputs.size(); ++i) {
      fmt::print("q{} = {:.12f}\n", i + 1, ik.inputs[i]);
    }
    const EulerUVW euler = EulerUVWFromRotation(pose->rotation);
    fmt::print(
        "pose: position {:.12f} {:.12f} {:.12f} m, alpha beta gamma {:.12f} {:.12f} "
        "{:.12f} rad\n",
        pose->position.x(), pose->position.y(), pose->position.z(), euler[0], euler[1], euler[2]);
  }
  return 0;
}

}  // namespace pkmcal::app
