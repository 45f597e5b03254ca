#include "pkmcal/mechanisms/prs3/prs3_calibration.h"

#include <fmt/format.h>

#include <cmath>

#include "pkmcal/constraints/planar_point_on_circle.h"
#include "pkmcal/constraints/plane_frame.h"
#include "pkmcal/constraints/point_on_plane.h"
#include "pkmcal/constraints/point_on_sphere.h"
#include "pkmcal/framework/actuator_gains.h"
#include "pkmcal/framework/plan_building.h"

namespace pkmcal::prs3 {
namespace {

std::string Block(int limb, const char* role) { return ChainBlockName("limb", limb, role); }

SubProblem LimbPlaneProblem(const ParameterStore& parameters, const MeasurementSet& data, int limb,
                            const CalibrationOptions& /*options*/) {
  SubProblem part;
  part.label = fmt::format("limb {}", limb);
  part.limb = limb;
  for (const char* role : {"n", "d", "s"}) part.blocks->Add(parameters.Get(Block(limb, role)));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  const std::vector<std::string> names = {Block(limb, "n"), Block(limb, "d"), Block(limb, "s")};
  part.problem->AddTermOnBlocks(std::make_shared<PointOnPlane>(MeasuredPoses(data)),
                                BlocksNamed(*part.blocks, names));
  for (const std::string& name : names) part.problem->SetFree(name);
  part.write_back = [names](const ParameterStore& solved, ParameterStore& out) {
    for (const std::string& name : names) out.Put(solved.Get(name));
  };
  return part;
}

SubProblem PlanarLinkageProblem(const ParameterStore& parameters, const MeasurementSet& data,
                                int limb, const CalibrationOptions& options) {
  SubProblem part;
  part.label = fmt::format("limb {}", limb);
  part.limb = limb;
  const Eigen::Vector3d n = Vector3Value(parameters, Block(limb, "n"));
  const double d = ScalarValue(parameters, Block(limb, "d"));
  const Eigen::Vector3d s = Vector3Value(parameters, Block(limb, "s"));
  const Eigen::Vector3d Q = Vector3Value(parameters, Block(limb, "Q"));
  const Eigen::Vector3d qhat = Vector3Value(parameters, Block(limb, "qhat"));
  // The limb plane's frame {O_i} (Eq. 12), x towards the slider's foot point.
  const Pose frame = PlaneFrame(n, d, Eigen::Vector3d(Q.x(), Q.y(), 0.0));
  const Pose to_local = frame.Inverse();
  const Eigen::Vector3d Q_local = to_local.Apply(Q);
  const Eigen::Vector3d qhat_local = to_local.rotation * qhat;
  const std::string r_Q = Block(limb, "r_Q"), phi = Block(limb, "phi"), l = Block(limb, "l");
  part.blocks->AddEuclidean(r_Q, Q_local.head<2>());
  part.blocks->Add({phi,
                    Eigen::VectorXd::Constant(1, std::atan2(qhat_local.y(), qhat_local.x())),
                    std::make_shared<AngleManifold>(),
                    {},
                    {}});
  part.blocks->Add(parameters.Get(l));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  std::vector<Eigen::Vector2d> joints;
  joints.reserve(data.rows.size());  // (grown by doubling, it held up to twice the poses)
  for (const Measurement& m : data.rows) {
    joints.push_back(to_local.Apply(m.pose.Apply(s)).head<2>());  // rbar_S in {O_i}
  }
  const ActuatorInput input = TakeActuatorInput(part, parameters, data, "limb", limb, options);
  part.problem->AddTermOnBlocks(std::make_shared<PlanarPointOnSlidingCircle>(
                                    std::move(joints), input.inputs, input.with_gain()),
                                input.Blocks(part, BlocksNamed(*part.blocks, {r_Q, phi, l})));
  for (const std::string& name : {r_Q, phi, l}) part.problem->SetFree(name);
  part.write_back = [frame, limb, r_Q, phi, l, input](const ParameterStore& solved,
                                                      ParameterStore& out) {
    input.WriteBack(solved, out);
    // Eq. (16): back to {S}, the 2-D r_Q padded to 3-D.
    const Eigen::Vector2d r = solved.Get(r_Q).value;
    const double angle = solved.Get(phi).value[0];
    out.Get(Block(limb, "Q")).value = frame.Apply(Eigen::Vector3d(r.x(), r.y(), 0.0));
    out.Get(Block(limb, "qhat")).value =
        frame.rotation * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0);
    out.Get(l).value = solved.Get(l).value;
  };
  return part;
}

SubProblem LimbRefinementProblem(const ParameterStore& parameters, const MeasurementSet& data,
                                 int limb, const CalibrationOptions& options) {
  SubProblem part;
  part.label = fmt::format("limb {}", limb);
  part.limb = limb;
  const std::string n = Block(limb, "n"), d = Block(limb, "d"), s = Block(limb, "s"),
                    Q = Block(limb, "Q"), qhat = Block(limb, "qhat"), l = Block(limb, "l");
  const Eigen::Vector3d normal = Vector3Value(parameters, n);
  part.blocks->Add(parameters.Get(n));
  part.blocks->Add(parameters.Get(d));
  part.blocks->Add(parameters.Get(s));
  // Q and qhat move within the plane step 2 found: their out-of-plane components change the
  // link lengths only to second order, a null direction of this problem.
  part.blocks->Add(
      {Q, parameters.Get(Q).value, std::make_shared<PointInPlaneManifold>(normal), {}, {}});
  part.blocks->Add({qhat,
                    parameters.Get(qhat).value,
                    std::make_shared<DirectionInPlaneManifold>(normal),
                    {},
                    {}});
  part.blocks->Add(parameters.Get(l));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  part.problem->AddTermOnBlocks(std::make_shared<PointOnPlane>(MeasuredPoses(data)),
                                BlocksNamed(*part.blocks, {n, d, s}));
  const ActuatorInput input = TakeActuatorInput(part, parameters, data, "limb", limb, options);
  part.problem->AddTermOnBlocks(
      std::make_shared<PointOnSlidingSphere>(MeasuredPoses(data), input.inputs, input.with_gain()),
      input.Blocks(part, BlocksNamed(*part.blocks, {s, Q, qhat, l})));
  const std::vector<std::string> names = {n, d, s, Q, qhat, l};
  for (const std::string& name : names) part.problem->SetFree(name);
  part.write_back = [names, input](const ParameterStore& solved, ParameterStore& out) {
    for (const std::string& name : names) out.Get(name).value = solved.Get(name).value;
    input.WriteBack(solved, out);
  };
  return part;
}

}  // namespace

std::unique_ptr<CalibrationPlan> MakePrs3CalibrationPlan(const Prs3Geometry& start,
                                                         std::shared_ptr<const MeasurementSet> data,
                                                         const CalibrationOptions& options) {
  auto plan = std::make_unique<CalibrationPlan>();
  for (int limb = 1; limb <= 3; ++limb) {
    const Prs3Limb& g = start.limbs[limb - 1];
    plan->initial().AddUnitVector(Block(limb, "n"), g.n);
    plan->initial().AddScalar(Block(limb, "d"), g.d);
    plan->initial().AddEuclidean(Block(limb, "s"), g.s);
    plan->initial().AddEuclidean(Block(limb, "Q"), g.Q);
    plan->initial().AddUnitVector(Block(limb, "qhat"), g.qhat);
    plan->initial().AddScalar(Block(limb, "l"), g.l);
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
  plan->AddStage({kLimbPlanesStage,
                  {},
                  ChainBlockNames("limb", 3, {"n", "d", "s"}),
                  ChainBlockNames("limb", 3, {"n", "d", "s"}),
                  per_limb(&LimbPlaneProblem)});
  plan->AddStage({kPlanarLinkagesStage,
                  {kLimbPlanesStage},
                  ChainBlockNames("limb", 3, {"n", "d", "s", "Q", "qhat", "l"}),
                  with_gains(ChainBlockNames("limb", 3, {"Q", "qhat", "l"})),
                  per_limb(&PlanarLinkageProblem)});
  if (options.refine) {
    const std::vector<std::string> all =
        ChainBlockNames("limb", 3, {"n", "d", "s", "Q", "qhat", "l"});
    plan->AddStage({kLimbRefinementStage,
                    {kPlanarLinkagesStage},
                    all,
                    with_gains(all),
                    per_limb(&LimbRefinementProblem)});
  }
  return plan;
}

Prs3Geometry GeometryFromParameters(const ParameterStore& parameters) {
  Prs3Geometry geometry;
  for (int limb = 1; limb <= 3; ++limb) {
    Prs3Limb& g = geometry.limbs[limb - 1];
    g.n = Vector3Value(parameters, Block(limb, "n")).normalized();
    g.d = ScalarValue(parameters, Block(limb, "d"));
    g.s = Vector3Value(parameters, Block(limb, "s"));
    g.Q = Vector3Value(parameters, Block(limb, "Q"));
    g.qhat = Vector3Value(parameters, Block(limb, "qhat")).normalized();
    g.l = ScalarValue(parameters, Block(limb, "l"));
  }
  return geometry;
}

}  // namespace pkmcal::prs3
