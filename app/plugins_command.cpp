#include "plugins_command.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "command_support.h"
#include "pkmcal/framework/model_file.h"

namespace pkmcal::app {
namespace {

// The independent coordinates of the type's default machine (its `init` model); a type
// whose default cannot be built says the 6-DOF coordinates' names.
std::vector<std::string> IndependentCoordinatesOf(const MechanismRegistry& mechanisms,
                                                  const MechanismType& type) {
  try {
    ModelWriter nominal;
    type.write_default_nominal(nominal);
    const ModelFile model = ModelFile::Create(type.name, std::move(nominal));
    return CreateMechanism(mechanisms, model)->IndependentCoordinates();
  } catch (const std::exception&) {
    return {"x", "y", "z", "alpha", "beta", "gamma"};
  }
}

// Why the declared degrees of freedom differ from the Gruebler-Kutzbach count (the topology's
// declared exception); empty when they agree.
std::string MobilityReason(const Topology& topology) {
  if (topology.GrueblerKutzbachMobility() == topology.degrees_of_freedom()) return {};
  if (topology.mobility_exception()) return topology.mobility_exception()->reason;
  return "no reason declared";  // Register refuses such a topology
}

}  // namespace

int RunPlugins(const MechanismRegistry& mechanisms, const OptimizerRegistry& optimizers,
               const PluginsOptions& options) {
  const std::vector<const MechanismType*> types = mechanisms.Types();
  if (options.json) {
    // {"mechanisms": [{"name", "actuators", "source"}, ...], "optimizers": [...]}, plus the
    // topology's summary where a type declares one.
    nlohmann::json list = nlohmann::json::array();
    for (const MechanismType* type : types) {
      nlohmann::json entry = {
          {"name", type->name}, {"actuators", type->num_actuators}, {"source", type->source}};
      entry["independent_coordinates"] = IndependentCoordinatesOf(mechanisms, *type);
      if (type->topology) {
        entry["degrees_of_freedom"] = type->topology->degrees_of_freedom();
        entry["topology"] = type->topology->Summary();
        entry["gruebler_mobility"] = type->topology->GrueblerKutzbachMobility();
        if (const std::string why = MobilityReason(*type->topology); !why.empty()) {
          entry["mobility_exception"] = why;
        }
      }
      list.push_back(std::move(entry));
    }
    const nlohmann::json out = {{"mechanisms", std::move(list)},
                                {"optimizers", optimizers.Names()}};
    fmt::print("{}\n", OutputJson(out, 2));
    return 0;
  }
  fmt::print("mechanisms:\n");
  for (const MechanismType* type : types) {
    fmt::print("  {:<12} {} actuators  {}\n", type->name, type->num_actuators, type->source);
    if (type->topology) {
      const Topology& topology = *type->topology;
      fmt::print("  {:<12} {}\n", "", topology.Summary());
      const std::string why = MobilityReason(topology);
      fmt::print("  {:<12} degrees of freedom {}, Gruebler count {}{}\n", "",
                 topology.degrees_of_freedom(), topology.GrueblerKutzbachMobility(),
                 why.empty() ? "" : ": " + why);
    }
  }
  fmt::print("optimizers:\n");
  for (const std::string& name : optimizers.Names()) fmt::print("  {}\n", name);
  return 0;
}

}  // namespace pkmcal::app
