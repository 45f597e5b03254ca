// A plugin that registers a name already taken by a built-in mechanism ("3-PRS").
#include "pkmcal/framework/plugin_api.h"

namespace {

pkmcal::MechanismType TakenName() {
  pkmcal::MechanismType type;
  type.name = "3-PRS";
  type.num_actuators = 3;
  type.create = [](const pkmcal::ModelNode&, const std::optional<pkmcal::ModelNode>&) {
    return std::unique_ptr<pkmcal::Mechanism>();
  };
  type.topology.emplace(3);
  for (const char* limb : {"limb 1", "limb 2", "limb 3"}) {
    type.topology->AddSerialLimb(limb, {pkmcal::JointType::kPrismatic, pkmcal::JointType::kRevolute,
                                        pkmcal::JointType::kSpherical});
  }
  return type;
}

}  // namespace

PKMCAL_REGISTER_MECHANISM_PLUGIN(TakenName);
