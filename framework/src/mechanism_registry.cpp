#include "pkmcal/framework/mechanism_registry.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "pkmcal/framework/actuator_gains.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/model_file.h"

namespace pkmcal {

void MechanismRegistry::Register(MechanismType type) {
  if (type.name.empty()) throw UsageError("a mechanism type must have a name");
  if (types_.count(type.name)) {
    throw UsageError(fmt::format("mechanism '{}' is already registered (by {})", type.name,
                                 types_.at(type.name).source));
  }
  if (!type.create || type.num_actuators <= 0) {
    throw UsageError(
        fmt::format("mechanism '{}' is incomplete: it needs a factory and a "
                    "positive number of actuators",
                    type.name));
  }
  if (!type.topology) {
    throw TopologyError(
        fmt::format("mechanism '{}' declares no topology (its bodies, joints and "
                    "limbs: MechanismType::topology, pkmcal/framework/topology.h)",
                    type.name));
  }
  try {
    type.topology->Check();
  } catch (const TopologyError& e) {
    throw TopologyError(fmt::format("mechanism '{}': {}", type.name, e.what()));
  }
  const std::string name = type.name;
  types_.emplace(name, std::move(type));
}

bool MechanismRegistry::Contains(const std::string& name) const { return types_.count(name) > 0; }

const MechanismType& MechanismRegistry::Find(const std::string& name) const {
  const auto it = types_.find(name);
  if (it == types_.end()) {
    throw UsageError(
        fmt::format("unknown mechanism '{}' (registered: {})", name, fmt::join(Names(), ", ")));
  }
  return it->second;
}

std::vector<std::string> MechanismRegistry::Names() const {
  std::vector<std::string> names;
  for (const auto& [name, type] : types_) names.push_back(name);
  return names;
}

std::vector<const MechanismType*> MechanismRegistry::Types() const {
  std::vector<const MechanismType*> types;
  for (const auto& [name, type] : types_) types.push_back(&type);
  return types;
}

std::unique_ptr<Mechanism> CreateMechanism(const MechanismRegistry& registry,
                                           const ModelFile& model) {
  // An unknown name is a usage error: most often the plugin that registers it was not loaded.
  if (!registry.Contains(model.mechanism())) {
    throw UsageError(fmt::format("{}: unknown mechanism '{}' (registered: {})", model.source(),
                                 model.mechanism(), fmt::join(registry.Names(), ", ")));
  }
  const MechanismType& type = registry.Find(model.mechanism());
  const std::optional<ModelNode> identified = model.identified();
  std::unique_ptr<Mechanism> machine = type.create(model.nominal(), identified);
  const Eigen::VectorXd gains = ReadActuatorGains(identified ? *identified : model.nominal(),
                                                  type.chain, machine->num_actuators());
  return std::make_unique<GainedMechanism>(std::move(machine), gains, type.chain);
}

}  // namespace pkmcal
