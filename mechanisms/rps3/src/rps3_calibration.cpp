#include "pkmcal/mechanisms/rps3/rps3_calibration.h"

#include <fmt/format.h>

#include "pkmcal/constraints/planar_point_on_circle.h"
#include "pkmcal/constraints/plane_frame.h"
#include "pkmcal/constraints/point_on_plane.h"
#include "pkmcal/constraints/point_on_sphere.h"
#include "pkmcal/framework/actuator_gains.h"
#include "pkmcal/framework/plan_building.h"

namespace pkmcal::rps3 {
namespace {

std::string Block(int limb, const char* role) { return ChainBlockName("limb", limb, role); }

SubProblem LegPlaneProblem(const ParameterStore& parameters, const MeasurementSet& data, int limb,
                           const CalibrationOptions& /*options*/) {
  SubProblem part;
  part.label = fmt::format("limb {}", limb);
  part.limb = limb;
  const std::vector<std::string> names = {Block(limb, "n"), Block(limb, "d"), Block(limb, "s")};
  for (const std::string& name : names) part.blocks->Add(parameters.Get(name));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  part.problem->AddTermOnBlocks(std::make_shared<PointOnPlane>(MeasuredPoses(data)),
                                BlocksNamed(*part.blocks, names));
  for (const std::string& name : names) part.problem->SetFree(name);
  part.write_back = [names](const ParameterStore& solved, ParameterStore& out) {
    for (const std::string& name : names) out.Put(solved.Get(name));
  };
  return part;
}

SubProblem PlanarLegProblem(const ParameterStore& parameters, const MeasurementSet& data, int limb,
                            const CalibrationOptions& options) {
  SubProblem part;
  part.label = fmt::format("limb {}", limb);
  part.limb = limb;
  const Eigen::Vector3d n = Vector3Value(parameters, Block(limb, "n"));
  const double d = ScalarValue(parameters, Block(limb, "d"));
  const Eigen::Vector3d s = Vector3Value(parameters, Block(limb, "s"));
  const Eigen::Vector3d A = Vector3Value(parameters, Block(limb, "A"));
  // The leg plane's frame {O_i} (the seed's Eq. 12), x towards the base joint.
  const Pose frame = PlaneFrame(n, d, A);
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
  const ActuatorInput input = TakeActuatorInput(part, parameters, data, "limb", limb, options);
  part.problem->AddTermOnBlocks(std::make_shared<PlanarPointOnGrowingCircle>(
                                    std::move(joints), input.inputs, input.with_gain()),
                                input.Blocks(part, BlocksNamed(*part.blocks, {r_A, L})));
  part.problem->SetFree(r_A);
  part.problem->SetFree(L);
  part.write_back = [frame, limb, r_A, L, input](const ParameterStore& solved,
                                                 ParameterStore& out) {
    input.WriteBack(solved, out);
    // Back to {S} (the seed's Eq. 16), the 2-D r_A padded to 3-D: A lies in the plane.
    const Eigen::Vector2d r = solved.Get(r_A).value;
    out.Get(Block(limb, "A")).value = frame.Apply(Eigen::Vector3d(r.x(), r.y(), 0.0));
    out.Get(L).value = solved.Get(L).value;
  };
  return part;
}

SubProblem LimbRefinementProblem(const ParameterStore& parameters, const MeasurementSet& data,
                                 int limb, const CalibrationOptions& options) {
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
                    std::make_shared<PointInPlaneManifold>(Vector3Value(parameters, n)),
                    {},
                    {}});
  part.blocks->Add(parameters.Get(L));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  part.problem->AddTermOnBlocks(std::make_shared<PointOnPlane>(MeasuredPoses(data)),
                                BlocksNamed(*part.blocks, {n, d, s}));
  const ActuatorInput input = TakeActuatorInput(part, parameters, data, "limb", limb, options);
  part.problem->AddTermOnBlocks(
      std::make_shared<PointOnGrowingSphere>(MeasuredPoses(data), input.inputs, input.with_gain()),
      input.Blocks(part, BlocksNamed(*part.blocks, {s, A, L})));
  const std::vector<std::string> names = {n, d, s, A, L};
  for (const std::string& name : names) part.problem->SetFree(name);
  part.write_back = [names, n, d, A, input](const ParameterStore& solved, ParameterStore& out) {
    for (const std::string& name : names) out.Get(name).value = solved.Get(name).value;
    input.WriteBack(solved, out);
    // The model's plane is the one through A: put A into the refined plane n.x = d.
    const Eigen::Vector3d normal = Vector3Value(solved, n).normalized();
    const Eigen::Vector3d point = Vector3Value(solved, A);
    out.Get(A).value = point - (normal.dot(point) - ScalarValue(solved, d)) * normal;
  };
  return part;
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
  using Make =
      SubProblem (*)(const ParameterStore&, const MeasurementSet&, int, const CalibrationOptions&);
  auto per_limb = [data, options](Make make) {
    return [data, make, options](const ParameterStore& parameters) {
      std::vector<SubProblem> parts;
      for (int limb = 1; limb <= 3; ++limb) {
        parts.push_back(make(parameters, *data, limb, options));
      }
      return parts;
    };
  };
  // With --gains the stages that use the inputs identify their gains too.
  auto with_gains = [&options](std::vector<std::string> blocks) {
    return WithGainBlocks(std::move(blocks), "limb", 3, options);
  };
  plan->AddStage({kLegPlanesStage,
                  {},
                  ChainBlockNames("limb", 3, {"n", "d", "s"}),
                  ChainBlockNames("limb", 3, {"n", "d", "s"}),
                  per_limb(&LegPlaneProblem)});
  plan->AddStage({kPlanarLegsStage,
                  {kLegPlanesStage},
                  ChainBlockNames("limb", 3, {"n", "d", "s", "A", "L"}),
                  with_gains(ChainBlockNames("limb", 3, {"A", "L"})),
                  per_limb(&PlanarLegProblem)});
  if (options.refine) {
    const std::vector<std::string> all = ChainBlockNames("limb", 3, {"n", "d", "s", "A", "L"});
    plan->AddStage({kLimbRefinementStage,
                    {kPlanarLegsStage},
                    all,
                    with_gains(all),
                    per_limb(&LimbRefinementProblem)});
  }
  return plan;
}

Rps3Geometry GeometryFromParameters(const ParameterStore& parameters) {
  Rps3Geometry geometry;
  for (int limb = 1; limb <= 3; ++limb) {
    Rps3Limb& g = geometry.limbs[limb - 1];
    g.n = Vector3Value(parameters, Block(limb, "n")).normalized();
    g.A = Vector3Value(parameters, Block(limb, "A"));
    g.s = Vector3Value(parameters, Block(limb, "s"));
    g.L = ScalarValue(parameters, Block(limb, "L"));
  }
  return geometry;
}

}  // namespace pkmcal::rps3
