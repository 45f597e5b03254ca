// The staged plan of a mechanism declared by its limbs (sphere_limbs.h):
//   stage "platform-orientation": R0 (block "platform_rotation", SO(3)) from the measured
//     orientations (ConstantOrientation: their chordal mean);
//   stage "limb-spheres", one sub-problem per limb on the poses (R0, p_j): the centre's path
//     and the arm length from |R0 e + p_j - c(q_j)| = L (PointOnSlidingSphere for a line,
//     PointOnSwingingSphere with CrankPerpendicular for a circle), with the actuator's gain
//     under --gains.
// Not determined by the data, and so fixed (kept at its start, the nominal): the platform
// joints e. With R = R0 in every pose, e enters only through C - R0 e (line) or A - R0 e
// (circle): moving e by d and the centre's path by R0 d changes nothing measurable.
#include <fmt/format.h>

#include "pkmcal/constraints/point_on_sphere.h"
#include "pkmcal/constraints/point_on_swinging_sphere.h"
#include "pkmcal/framework/actuator_gains.h"
#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/manifold.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/plan_building.h"
#include "pkmcal/mechanisms/limbs/sphere_limbs.h"

namespace pkmcal::limbs {
namespace {

constexpr const char* kRotationBlock = "platform_rotation";
constexpr const char* kOrientationStage = "platform-orientation";
constexpr const char* kSpheresStage = "limb-spheres";

std::string Block(int limb, const std::string& role) { return ChainBlockName("limb", limb, role); }

// The blocks a limb's stage solves (e excluded: see above).
std::vector<std::string> SolvedRoles(CentrePath path) {
  if (path == CentrePath::kLine) return {"C", "a", "L"};
  return {"A", "axis", "c", "L"};
}

std::vector<std::string> SolvedBlocks(CentrePath path) {
  std::vector<std::string> names;
  for (int limb = 1; limb <= 3; ++limb) {
    for (const std::string& role : SolvedRoles(path)) names.push_back(Block(limb, role));
  }
  return names;
}

Eigen::Matrix3d RotationValue(const ParameterStore& parameters) {
  return Eigen::Map<const Eigen::Matrix3d>(parameters.Get(kRotationBlock).value.data());
}

SubProblem OrientationProblem(const ParameterStore& parameters, const MeasurementSet& data) {
  SubProblem part;
  part.label = "platform";
  part.blocks->Add(parameters.Get(kRotationBlock));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  std::vector<Eigen::Matrix3d> rotations;
  rotations.reserve(data.rows.size());
  for (const Pose& pose : MeasuredPoses(data)) rotations.push_back(pose.rotation);
  part.problem->AddTermOnBlocks(std::make_shared<ConstantOrientation>(std::move(rotations)),
                                BlocksNamed(*part.blocks, {kRotationBlock}));
  part.problem->SetFree(kRotationBlock);
  part.write_back = [](const ParameterStore& solved, ParameterStore& out) {
    out.Put(solved.Get(kRotationBlock));
  };
  return part;
}

SubProblem LimbProblem(CentrePath path, const ParameterStore& parameters,
                       const MeasurementSet& data, int limb, const CalibrationOptions& options) {
  SubProblem part;
  part.label = fmt::format("limb {}", limb);
  part.limb = limb;
  const std::vector<std::string> solved = [&] {
    std::vector<std::string> names;
    for (const std::string& role : SolvedRoles(path)) names.push_back(Block(limb, role));
    return names;
  }();
  const std::string e = Block(limb, "e");
  part.blocks->Add(parameters.Get(e));
  for (const std::string& name : solved) part.blocks->Add(parameters.Get(name));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  // The poses as the platform's constant orientation makes them: (R0, p_j).
  const Eigen::Matrix3d R0 = RotationValue(parameters);
  std::vector<Pose> poses;
  poses.reserve(data.rows.size());
  for (const Measurement& m : data.rows) poses.push_back({R0, m.pose.position});
  const ActuatorInput input = TakeActuatorInput(part, parameters, data, "limb", limb, options);
  std::vector<std::string> blocks = {e};
  blocks.insert(blocks.end(), solved.begin(), solved.end());
  if (path == CentrePath::kLine) {
    part.problem->AddTermOnBlocks(
        std::make_shared<PointOnSlidingSphere>(std::move(poses), input.inputs, input.with_gain()),
        input.Blocks(part, BlocksNamed(*part.blocks, blocks)));
  } else {
    part.problem->AddTermOnBlocks(
        std::make_shared<PointOnSwingingSphere>(std::move(poses), input.inputs, input.with_gain()),
        input.Blocks(part, BlocksNamed(*part.blocks, blocks)));
    part.problem->AddTermOnBlocks(
        std::make_shared<CrankPerpendicular>(),
        BlocksNamed(*part.blocks, {Block(limb, "c"), Block(limb, "axis")}));
  }
  for (const std::string& name : solved) part.problem->SetFree(name);
  part.write_back = [solved, input](const ParameterStore& result, ParameterStore& out) {
    for (const std::string& name : solved) out.Put(result.Get(name));
    input.WriteBack(result, out);
  };
  return part;
}

}  // namespace

std::unique_ptr<CalibrationPlan> SphereLimbMechanism::MakeCalibrationPlan(
    std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const {
  const CentrePath path = declaration_.path;
  auto plan = std::make_unique<CalibrationPlan>();
  ParameterBlock rotation;
  rotation.name = kRotationBlock;
  rotation.value = Eigen::Map<const Eigen::VectorXd>(geometry_.R0.data(), 9);
  rotation.manifold = std::make_shared<RotationManifold>();
  plan->initial().Add(rotation);
  for (int limb = 1; limb <= 3; ++limb) {
    const SphereLimb& g = geometry_.limbs[limb - 1];
    if (path == CentrePath::kLine) {
      plan->initial().AddEuclidean(Block(limb, "C"), g.point);
      plan->initial().AddUnitVector(Block(limb, "a"), g.direction);
    } else {
      plan->initial().AddEuclidean(Block(limb, "A"), g.point);
      plan->initial().AddUnitVector(Block(limb, "axis"), g.direction);
      plan->initial().AddEuclidean(Block(limb, "c"), g.crank);
    }
    plan->initial().AddEuclidean(Block(limb, "e"), g.e);
    plan->initial().AddScalar(Block(limb, "L"), g.L);
  }
  plan->AddStage({kOrientationStage,
                  {},
                  {kRotationBlock},
                  {kRotationBlock},
                  [data](const ParameterStore& parameters) {
                    std::vector<SubProblem> parts;
                    parts.push_back(OrientationProblem(parameters, *data));
                    return parts;
                  }});
  std::vector<std::string> consumes = SolvedBlocks(path);
  consumes.push_back(kRotationBlock);
  for (int limb = 1; limb <= 3; ++limb) consumes.push_back(Block(limb, "e"));
  plan->AddStage({kSpheresStage,
                  {kOrientationStage},
                  consumes,
                  WithGainBlocks(SolvedBlocks(path), "limb", 3, options),
                  [path, data, options](const ParameterStore& parameters) {
                    std::vector<SubProblem> parts;
                    for (int limb = 1; limb <= 3; ++limb) {
                      parts.push_back(LimbProblem(path, parameters, *data, limb, options));
                    }
                    return parts;
                  }});
  return plan;
}

std::unique_ptr<Mechanism> SphereLimbMechanism::WithParameters(
    const ParameterStore& parameters) const {
  SphereLimbGeometry g = geometry_;
  g.R0 = RotationValue(parameters);
  const CentrePath path = declaration_.path;
  for (int limb = 1; limb <= 3; ++limb) {
    SphereLimb& l = g.limbs[limb - 1];
    l.point = Vector3Value(parameters, Block(limb, path == CentrePath::kLine ? "C" : "A"));
    l.direction = Vector3Value(parameters, Block(limb, path == CentrePath::kLine ? "a" : "axis"));
    if (path == CentrePath::kCircle) l.crank = Vector3Value(parameters, Block(limb, "c"));
    l.e = Vector3Value(parameters, Block(limb, "e"));
    l.L = ScalarValue(parameters, Block(limb, "L"));
  }
  return std::make_unique<SphereLimbMechanism>(declaration_, g);
}

std::unique_ptr<ParameterStore> SphereLimbMechanism::Parameters() const {
  auto store = std::make_unique<ParameterStore>();
  ParameterBlock rotation;
  rotation.name = kRotationBlock;
  rotation.value = Eigen::Map<const Eigen::VectorXd>(geometry_.R0.data(), 9);
  rotation.manifold = std::make_shared<RotationManifold>();
  store->Add(rotation);
  const bool line = declaration_.path == CentrePath::kLine;
  for (int limb = 1; limb <= 3; ++limb) {
    const SphereLimb& g = geometry_.limbs[limb - 1];
    store->AddEuclidean(Block(limb, line ? "C" : "A"), g.point);
    store->AddUnitVector(Block(limb, line ? "a" : "axis"), g.direction);
    if (!line) store->AddEuclidean(Block(limb, "c"), g.crank);
    store->AddEuclidean(Block(limb, "e"), g.e);
    store->AddScalar(Block(limb, "L"), g.L);
  }
  return store;
}

Eigen::MatrixXd SphereLimbMechanism::ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                                              const Pose& pose) const {
  // Columns: R0 (9, column by column), then per limb point (3), direction (3), [crank (3)],
  // e (3), L (1).
  const bool line = declaration_.path == CentrePath::kLine;
  const int per_limb = line ? 10 : 13;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 9 + 3 * per_limb);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      // d(R R0^T) / d R0(i, j) = R e_j e_i^T; the orientation rows are vee(skew(.)).
      const Eigen::Matrix3d dS = pose.rotation.col(j) * Eigen::RowVector3d::Unit(i);
      const Eigen::Matrix3d skew = 0.5 * (dS - dS.transpose());
      J.block<3, 1>(3, 3 * j + i) = Eigen::Vector3d(skew(2, 1), skew(0, 2), skew(1, 0));
    }
  }
  for (int k = 0; k < 3; ++k) {
    const SphereLimb& limb = geometry_.limbs[k];
    const double q = inputs[k];
    const Eigen::Vector3d w =
        pose.rotation * limb.e + pose.position - LimbCentre(declaration_.path, limb, q);
    const Eigen::RowVector3d u = w.transpose() / w.norm();
    int column = 9 + per_limb * k;
    J.block<1, 3>(k, column) = -u;
    column += 3;
    if (line) {
      J.block<1, 3>(k, column) = -q * u;
      column += 3;
    } else {
      const Eigen::Vector3d& n = limb.direction;
      const Eigen::Vector3d& c = limb.crank;
      Eigen::Matrix3d skew_c;
      skew_c << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0;
      Eigen::Matrix3d skew_n;
      skew_n << 0, -n.z(), n.y(), n.z(), 0, -n.x(), -n.y(), n.x(), 0;
      const double cq = std::cos(q), sq = std::sin(q);
      const Eigen::Matrix3d d_n =
          -sq * skew_c + (1.0 - cq) * (n * c.transpose() + n.dot(c) * Eigen::Matrix3d::Identity());
      const Eigen::Matrix3d M =
          cq * Eigen::Matrix3d::Identity() + sq * skew_n + (1.0 - cq) * n * n.transpose();
      J.block<1, 3>(k, column) = -u * d_n;
      J.block<1, 3>(k, column + 3) = -u * M;
      column += 6;
    }
    J.block<1, 3>(k, column) = u * pose.rotation;
    J(k, column + 3) = -1.0;
  }
  return J;
}

}  // namespace pkmcal::limbs
