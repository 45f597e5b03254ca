// The staged plan of a mechanism declared by its limbs (sphere_limbs.h).
// kTranslation:
//   stage "platform-orientation": R0 (block "platform_rotation", SO(3)) from the measured
//     orientations (ConstantOrientation: their chordal mean);
//   stage "limb-spheres", one sub-problem per limb on the poses (R0, p_j): the centre's path
//     and the arm length from |R0 e + p_j - c(q_j)| = L (PointOnSlidingSphere for a line,
//     PointOnSwingingSphere with CrankPerpendicular for a circle, PointOnGrowingSphere for a
//     growing radius), with the actuator's gain under --gains.
//   Not determined by the data, and so fixed (kept at its start, the nominal): the platform
//   joints e. With R = R0 in every pose, e enters only through C - R0 e (line) or A - R0 e
//   (circle, growing): moving e by d and the centre's path by R0 d changes nothing measurable.
// kFull: the one stage "limb-spheres", one sub-problem per limb on the measured poses
//   (R_j, p_j), the same constraint with e free too (the platform turns, so e is seen apart
//   from the centre), as the 6-UPS's plan does per leg.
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

// The path's blocks in the order of its constraint after e: (C, a), (A, axis, c) or (A).
std::vector<std::string> PathRoles(CentrePath path) {
  if (path == CentrePath::kLine) return {"C", "a"};
  if (path == CentrePath::kGrowing) return {"A"};
  return {"A", "axis", "c"};
}

// The roles a limb's stage solves, in the constraint's order: e (kFull only: see above), the
// path's, L.
std::vector<std::string> SolvedRoles(const SphereLimbDeclaration& declaration) {
  std::vector<std::string> roles;
  if (declaration.motion == PlatformMotion::kFull) roles.push_back("e");
  for (const std::string& role : PathRoles(declaration.path)) roles.push_back(role);
  roles.push_back("L");
  return roles;
}

std::string Block(const SphereLimbDeclaration& declaration, int limb, const std::string& role) {
  return ChainBlockName(declaration.chain, limb, role);
}

std::vector<std::string> SolvedBlocks(const SphereLimbDeclaration& declaration) {
  std::vector<std::string> names;
  for (int limb = 1; limb <= LimbCount(declaration); ++limb) {
    for (const std::string& role : SolvedRoles(declaration)) {
      names.push_back(Block(declaration, limb, role));
    }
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

SubProblem LimbProblem(const SphereLimbDeclaration& declaration, const ParameterStore& parameters,
                       const MeasurementSet& data, int limb, const CalibrationOptions& options) {
  const CentrePath path = declaration.path;
  const bool translational = declaration.motion == PlatformMotion::kTranslation;
  SubProblem part;
  part.label = fmt::format("{} {}", declaration.chain, limb);
  part.limb = limb;
  std::vector<std::string> solved;
  for (const std::string& role : SolvedRoles(declaration)) {
    solved.push_back(Block(declaration, limb, role));
  }
  // The constraint's blocks: e, the path's, L.
  std::vector<std::string> blocks = solved;
  const std::string e = Block(declaration, limb, "e");
  if (translational) {
    blocks.insert(blocks.begin(), e);
    part.blocks->Add(parameters.Get(e));
  }
  for (const std::string& name : solved) part.blocks->Add(parameters.Get(name));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  // The poses as measured (a view of the rows, no copy), or as the platform's constant
  // orientation makes them: (R0, p_j).
  PoseSeries poses = MeasuredPoses(data);
  if (translational) {
    const Eigen::Matrix3d R0 = RotationValue(parameters);
    std::vector<Pose> turned;
    turned.reserve(data.rows.size());
    for (const Measurement& m : data.rows) turned.push_back({R0, m.pose.position});
    poses = PoseSeries(std::move(turned));
  }
  const ActuatorInput input =
      TakeActuatorInput(part, parameters, data, declaration.chain, limb, options);
  const auto terms = input.Blocks(part, BlocksNamed(*part.blocks, blocks));
  if (path == CentrePath::kLine) {
    part.problem->AddTermOnBlocks(
        std::make_shared<PointOnSlidingSphere>(std::move(poses), input.inputs, input.with_gain()),
        terms);
  } else if (path == CentrePath::kGrowing) {
    part.problem->AddTermOnBlocks(
        std::make_shared<PointOnGrowingSphere>(std::move(poses), input.inputs, input.with_gain()),
        terms);
  } else {
    part.problem->AddTermOnBlocks(
        std::make_shared<PointOnSwingingSphere>(std::move(poses), input.inputs, input.with_gain()),
        terms);
    part.problem->AddTermOnBlocks(std::make_shared<CrankPerpendicular>(),
                                  BlocksNamed(*part.blocks, {Block(declaration, limb, "c"),
                                                             Block(declaration, limb, "axis")}));
  }
  for (const std::string& name : solved) part.problem->SetFree(name);
  part.write_back = [solved, input](const ParameterStore& result, ParameterStore& out) {
    for (const std::string& name : solved) out.Put(result.Get(name));
    input.WriteBack(result, out);
  };
  return part;
}

// The blocks of a geometry, as Parameters() and the plan's start name them.
void AddBlocks(const SphereLimbDeclaration& declaration, const SphereLimbGeometry& geometry,
               ParameterStore& store) {
  if (declaration.motion == PlatformMotion::kTranslation) {
    ParameterBlock rotation;
    rotation.name = kRotationBlock;
    rotation.value = Eigen::Map<const Eigen::VectorXd>(geometry.R0.data(), 9);
    rotation.manifold = std::make_shared<RotationManifold>();
    store.Add(rotation);
  }
  const CentrePath path = declaration.path;
  const std::vector<std::string> roles = PathRoles(path);
  for (int limb = 1; limb <= LimbCount(declaration); ++limb) {
    const SphereLimb& g = geometry.limbs[limb - 1];
    store.AddEuclidean(Block(declaration, limb, roles[0]), g.point);
    if (path != CentrePath::kGrowing)
      store.AddUnitVector(Block(declaration, limb, roles[1]), g.direction);
    if (path == CentrePath::kCircle) store.AddEuclidean(Block(declaration, limb, "c"), g.crank);
    store.AddEuclidean(Block(declaration, limb, "e"), g.e);
    store.AddScalar(Block(declaration, limb, "L"), g.L);
  }
}

}  // namespace

std::unique_ptr<CalibrationPlan> SphereLimbMechanism::MakeCalibrationPlan(
    std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const {
  auto plan = std::make_unique<CalibrationPlan>();
  AddBlocks(declaration_, geometry_, plan->initial());
  const int count = LimbCount(declaration_);
  std::vector<std::string> consumes = SolvedBlocks(declaration_);
  std::vector<std::string> depends;
  if (Translational()) {
    plan->AddStage({kOrientationStage,
                    {},
                    {kRotationBlock},
                    {kRotationBlock},
                    [data](const ParameterStore& parameters) {
                      std::vector<SubProblem> parts;
                      parts.push_back(OrientationProblem(parameters, *data));
                      return parts;
                    }});
    depends.push_back(kOrientationStage);
    consumes.push_back(kRotationBlock);
    for (int limb = 1; limb <= count; ++limb) consumes.push_back(Block(declaration_, limb, "e"));
  }
  const SphereLimbDeclaration declaration = declaration_;
  plan->AddStage({kSpheresStage, depends, consumes,
                  WithGainBlocks(SolvedBlocks(declaration_), declaration_.chain, count, options),
                  [declaration, data, options, count](const ParameterStore& parameters) {
                    std::vector<SubProblem> parts;
                    for (int limb = 1; limb <= count; ++limb) {
                      parts.push_back(LimbProblem(declaration, parameters, *data, limb, options));
                    }
                    return parts;
                  }});
  return plan;
}

std::unique_ptr<Mechanism> SphereLimbMechanism::WithParameters(
    const ParameterStore& parameters) const {
  SphereLimbGeometry g = geometry_;
  if (Translational()) g.R0 = RotationValue(parameters);
  const CentrePath path = declaration_.path;
  const std::vector<std::string> roles = PathRoles(path);
  for (int limb = 1; limb <= LimbCount(declaration_); ++limb) {
    SphereLimb& l = g.limbs[limb - 1];
    l.point = Vector3Value(parameters, Block(declaration_, limb, roles[0]));
    if (path != CentrePath::kGrowing) {
      l.direction = Vector3Value(parameters, Block(declaration_, limb, roles[1]));
    }
    if (path == CentrePath::kCircle)
      l.crank = Vector3Value(parameters, Block(declaration_, limb, "c"));
    l.e = Vector3Value(parameters, Block(declaration_, limb, "e"));
    l.L = ScalarValue(parameters, Block(declaration_, limb, "L"));
  }
  return std::make_unique<SphereLimbMechanism>(declaration_, g);
}

std::unique_ptr<ParameterStore> SphereLimbMechanism::Parameters() const {
  auto store = std::make_unique<ParameterStore>();
  AddBlocks(declaration_, geometry_, *store);
  return store;
}

Eigen::MatrixXd SphereLimbMechanism::ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                                              const Pose& pose) const {
  // Columns: kTranslation R0 (9, column by column); then per limb point (3), [direction (3)],
  // [crank (3)], e (3), L (1).
  const CentrePath path = declaration_.path;
  const int per_limb = path == CentrePath::kLine ? 10 : path == CentrePath::kCircle ? 13 : 7;
  const int offset = Translational() ? 9 : 0;
  const int count = LimbCount(declaration_);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, offset + count * per_limb);
  if (Translational()) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        // d(R R0^T) / d R0(i, j) = R e_j e_i^T; the orientation rows are vee(skew(.)).
        const Eigen::Matrix3d dS = pose.rotation.col(j) * Eigen::RowVector3d::Unit(i);
        const Eigen::Matrix3d skew = 0.5 * (dS - dS.transpose());
        J.block<3, 1>(3, 3 * j + i) = Eigen::Vector3d(skew(2, 1), skew(0, 2), skew(1, 0));
      }
    }
  }
  for (int k = 0; k < count; ++k) {
    const SphereLimb& limb = geometry_.limbs[k];
    const double q = inputs[k];
    const Eigen::Vector3d w = pose.rotation * limb.e + pose.position - LimbCentre(path, limb, q);
    const Eigen::RowVector3d u = w.transpose() / w.norm();
    int column = offset + per_limb * k;
    J.block<1, 3>(k, column) = -u;
    column += 3;
    if (path == CentrePath::kLine) {
      J.block<1, 3>(k, column) = -q * u;
      column += 3;
    } else if (path == CentrePath::kCircle) {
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
