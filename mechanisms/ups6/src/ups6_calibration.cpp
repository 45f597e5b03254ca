#include "pkmcal/mechanisms/ups6/ups6_calibration.h"

#include <fmt/format.h>

#include "pkmcal/constraints/point_on_sphere.h"
#include "pkmcal/framework/actuator_gains.h"
#include "pkmcal/framework/plan_building.h"

namespace pkmcal::ups6 {
namespace {

std::string Block(int leg, const char* role) { return ChainBlockName("leg", leg, role); }

SubProblem LegSphereProblem(const ParameterStore& parameters, const MeasurementSet& data, int leg,
                            const CalibrationOptions& options) {
  SubProblem part;
  part.label = fmt::format("leg {}", leg);
  part.limb = leg;
  // PointOnGrowingSphere reads (s, A, L): here (b, a, L).
  const std::vector<std::string> names = {Block(leg, "b"), Block(leg, "a"), Block(leg, "L")};
  for (const std::string& name : names) part.blocks->Add(parameters.Get(name));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  const ActuatorInput input = TakeActuatorInput(part, parameters, data, "leg", leg, options);
  part.problem->AddTermOnBlocks(
      std::make_shared<PointOnGrowingSphere>(MeasuredPoses(data), input.inputs, input.with_gain()),
      input.Blocks(part, BlocksNamed(*part.blocks, names)));
  for (const std::string& name : names) part.problem->SetFree(name);
  part.write_back = [names, input](const ParameterStore& solved, ParameterStore& out) {
    for (const std::string& name : names) out.Put(solved.Get(name));
    input.WriteBack(solved, out);
  };
  return part;
}

std::vector<std::string> LegBlocks() {
  std::vector<std::string> names;
  for (int leg = 1; leg <= 6; ++leg) {
    for (const char* role : {"a", "b", "L"}) names.push_back(Block(leg, role));
  }
  return names;
}

}  // namespace

std::unique_ptr<CalibrationPlan> MakeUps6CalibrationPlan(const Ups6Geometry& start,
                                                         std::shared_ptr<const MeasurementSet> data,
                                                         const CalibrationOptions& options) {
  auto plan = std::make_unique<CalibrationPlan>();
  for (int leg = 1; leg <= 6; ++leg) {
    const Ups6Leg& g = start.legs[leg - 1];
    plan->initial().AddEuclidean(Block(leg, "a"), g.a);
    plan->initial().AddEuclidean(Block(leg, "b"), g.b);
    plan->initial().AddScalar(Block(leg, "L"), g.L);
  }
  plan->AddStage({kLegSpheresStage,
                  {},
                  LegBlocks(),
                  WithGainBlocks(LegBlocks(), "leg", 6, options),
                  [data, options](const ParameterStore& parameters) {
                    std::vector<SubProblem> parts;
                    for (int leg = 1; leg <= 6; ++leg) {
                      parts.push_back(LegSphereProblem(parameters, *data, leg, options));
                    }
                    return parts;
                  }});
  return plan;
}

Ups6Geometry GeometryFromParameters(const ParameterStore& parameters) {
  Ups6Geometry geometry;
  for (int leg = 1; leg <= 6; ++leg) {
    Ups6Leg& g = geometry.legs[leg - 1];
    g.a = parameters.Get(Block(leg, "a")).value;
    g.b = parameters.Get(Block(leg, "b")).value;
    g.L = parameters.Get(Block(leg, "L")).value[0];
  }
  return geometry;
}

}  // namespace pkmcal::ups6
