#include "pkmcal/mechanisms/rps3/rps3_calibration.h"

#include <fmt/format.h>

#include "pkmcal/constraints/planar_point_on_circle.h"
#include "pkmcal/constraints/point_on_plane.h"
#include "pkmcal/constraints/point_on_sphere.h"

namespace pkmcal::rps3 {
namespace {

std::string Block(int limb, const char* role) { return fmt::format("limb{}.{}", limb, role); }

double Scalar(const ParameterStore& store, const std::string& name) {
  return store.Get(name).value[0];
}
Eigen::Vector3d Vector(const ParameterStore& store, const std::string& name) {
  return store.Get(name).value;
}

std::vector<ParameterBlock*> Lookup(ParameterStore& store, const std::vector<std::string>& names) {
  std::vector<ParameterBlock*> blocks;
  for (const std::string& name : names) blocks.push_back(&store.Get(name));
  return blocks;
}

std::vector<Pose> Poses(const MeasurementSet& data) {
  std::vector<Pose> poses;
  poses.reserve(data.rows.size());
  for (const Measurement& m : data.rows) poses.push_back(m.pose);
  return poses;
}

std::vector<double> Inputs(const MeasurementSet& data, int limb) {
  std::vector<double> inputs;
  inputs.reserve(data.rows.size());
  for (const Measurement& m : data.rows) inputs.push_back(m.inputs[limb - 1]);
  return inputs;
}

// The leg plane's frame {O_i} (the seed's Eq. 12): origin d n, x axis towards the base joint's
// projection onto the plane, z = n, y = z x x.
Pose LegPlaneFrame(const Eigen::Vector3d& n, double d, const Eigen::Vector3d& base_joint) {
  Pose frame;
  frame.position = d * n;
  Eigen::Vector3d x = base_joint - n.dot(base_joint) * n;
  if (x.norm() < 1e-9) x = n.unitOrthogonal();  // a joint on the normal through O: any x
  x.normalize();
  frame.rotation.col(0) = x;
  frame.rotation.col(1) = n.cross(x);
  frame.rotation.col(2) = n;
  return frame;
}

SubProblem LegPlaneProblem(const ParameterStore& parameters, const MeasurementSet& data, int limb) {
  SubProblem part;
  part.label = fmt::format("limb {}", limb);
  part.limb = limb;
  const std::vector<std::string> names = {Block(limb, "n"), Block(limb, "d"), Block(limb, "s")};
  for (const std::string& name : names) part.blocks->Add(parameters.Get(name));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  part.problem->AddTermOnBlocks(std::make_shared<PointOnPlane>(Poses(data)),
                                Lookup(*part.blocks, names));
  for (const std::string& name : names) part.problem->SetFree(name);
  part.write_back = [names](const ParameterStore& solved, ParameterStore& out) {
    for (const std::string& name : names) out.Put(solved.Get(name));
  };
  return part;
}

SubProblem PlanarLegProblem(const ParameterStore& parameters, const MeasurementSet& data,
                            int limb) {
  SubProblem part;
  part.label = fmt::format("limb {}", limb);
  part.limb = limb;
  const Eigen::Vector3d n = Vector(parameters, Block(limb, "n"));
  const double d = Scalar(parameters, Block(limb, "d"));
  const Eigen::Vector3d s = Vector(parameters, Block(limb, "s"));
  const Eigen::Vector3d A = Vector(parameters, Block(limb, "A"));
  const Pose frame = LegPlaneFrame(n, d, A);
  const Pose to_local = frame.Inverse();
  const std::string r_A = Block(limb, "r_A"), L = Block(limb, "L");
  // The starting A, projected into the plane step 1 found.
  part.blocks->AddEuclidean(r_A, to_local.Apply(A).head<2>());
  part.blocks->Add(parameters.Get(L));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  std::vector<Eigen::Vector2d> joints;
  joints.reserve(data.rows.size());
  for (const Measurement& m : data.rows) {
    joints.push_back(to_local.Apply(m.pose.Apply(s)).head<2>());  // rbar_S in {O_i}
  }
  part.problem->AddTermOnBlocks(
      std::make_shared<PlanarPointOnGrowingCircle>(std::move(joints), Inputs(data, limb)),
      Lookup(*part.blocks, {r_A, L}));
  part.problem->SetFree(r_A);
  part.problem->SetFree(L);
  part.write_back = [frame, limb, r_A, L](const ParameterStore& solved, ParameterStore& out) {
    // Back to {S} (the seed's Eq. 16), the 2-D r_A padded to 3-D: A lies in the plane.
    const Eigen::Vector2d r = solved.Get(r_A).value;
    out.Get(Block(limb, "A")).value = frame.Apply(Eigen::Vector3d(r.x(), r.y(), 0.0));
    out.Get(L).value = solved.Get(L).value;
  };
  return part;
}

SubProblem LimbRefinementProblem(const ParameterStore& parameters, const MeasurementSet& data,
                                 int limb) {
  SubProblem part;
  part.label = fmt::format("limb {}", limb);
  part.limb = limb;
  const std::string n = Block(limb, "n"), d = Block(limb, "d"), s = Block(limb, "s"),
                    A = Block(limb, "A"), L = Block(limb, "L");
  part.blocks->Add(parameters.Get(n));
  part.blocks->Add(parameters.Get(d));
  part.blocks->Add(parameters.Get(s));
  // A's component along n is the plane offset d, a block of its own here: A moves within the
  // plane step 2 found, where the leg residual sees it (along n it would change the leg
  // lengths only to second order: a null direction).
  part.blocks->Add({A,
                    parameters.Get(A).value,
                    std::make_shared<PointInPlaneManifold>(Vector(parameters, n)),
                    {},
                    {}});
  part.blocks->Add(parameters.Get(L));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  part.problem->AddTermOnBlocks(std::make_shared<PointOnPlane>(Poses(data)),
                                Lookup(*part.blocks, {n, d, s}));
  part.problem->AddTermOnBlocks(
      std::make_shared<PointOnGrowingSphere>(Poses(data), Inputs(data, limb)),
      Lookup(*part.blocks, {s, A, L}));
  const std::vector<std::string> names = {n, d, s, A, L};
  for (const std::string& name : names) part.problem->SetFree(name);
  part.write_back = [names, n, d, A](const ParameterStore& solved, ParameterStore& out) {
    for (const std::string& name : names) out.Get(name).value = solved.Get(name).value;
    // The model's plane is the one through A: put A into the refined plane n.x = d.
    const Eigen::Vector3d normal = Vector(solved, n).normalized();
    const Eigen::Vector3d point = Vector(solved, A);
    out.Get(A).value = point - (normal.dot(point) - Scalar(solved, d)) * normal;
  };
  return part;
}

std::vector<std::string> LimbBlocks(std::initializer_list<const char*> roles) {
  std::vector<std::string> names;
  for (int limb = 1; limb <= 3; ++limb) {
    for (const char* role : roles) names.push_back(Block(limb, role));
  }
  return names;
}

}  // namespace

std::unique_ptr<CalibrationPlan> MakeRps3CalibrationPlan(const Rps3Geometry& start,
                                                         std::shared_ptr<const MeasurementSet> data,
                                                         const CalibrationOptions& options) {
  auto plan = std::make_unique<CalibrationPlan>();
  for (int limb = 1; limb <= 3; ++limb) {
    const Rps3Limb& g = start.limbs[limb - 1];
    plan->initial().AddUnitVector(Block(limb, "n"), g.n);
    plan->initial().AddScalar(Block(limb, "d"), g.d());
    plan->initial().AddEuclidean(Block(limb, "s"), g.s);
    plan->initial().AddEuclidean(Block(limb, "A"), g.A);
    plan->initial().AddScalar(Block(limb, "L"), g.L);
  }
  auto per_limb = [data](SubProblem (*make)(const ParameterStore&, const MeasurementSet&, int)) {
    return [data, make](const ParameterStore& parameters) {
      std::vector<SubProblem> parts;
      for (int limb = 1; limb <= 3; ++limb) parts.push_back(make(parameters, *data, limb));
      return parts;
    };
  };
  plan->AddStage({kLegPlanesStage,
                  {},
                  LimbBlocks({"n", "d", "s"}),
                  LimbBlocks({"n", "d", "s"}),
                  per_limb(&LegPlaneProblem)});
  plan->AddStage({kPlanarLegsStage,
                  {kLegPlanesStage},
                  LimbBlocks({"n", "d", "s", "A", "L"}),
                  LimbBlocks({"A", "L"}),
                  per_limb(&PlanarLegProblem)});
  if (options.refine) {
    const std::vector<std::string> all = LimbBlocks({"n", "d", "s", "A", "L"});
    plan->AddStage(
        {kLimbRefinementStage, {kPlanarLegsStage}, all, all, per_limb(&LimbRefinementProblem)});
  }
  return plan;
}

Rps3Geometry GeometryFromParameters(const ParameterStore& parameters) {
  Rps3Geometry geometry;
  for (int limb = 1; limb <= 3; ++limb) {
    Rps3Limb& g = geometry.limbs[limb - 1];
    g.n = Vector(parameters, Block(limb, "n")).normalized();
    g.A = Vector(parameters, Block(limb, "A"));
    g.s = Vector(parameters, Block(limb, "s"));
    g.L = Scalar(parameters, Block(limb, "L"));
  }
  return geometry;
}

}  // namespace pkmcal::rps3
