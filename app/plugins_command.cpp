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
    if (type->topology) fmt::print("  {:<12} {}\n", "", type->topology->Summary());
  }
  fmt::print("optimizers:\n");
  for (const std::string& name : optimizers.Names()) fmt::print("  {}\n", name);
  return 0;
}

}  // namespace pkmcal::app
