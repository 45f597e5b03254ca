// A plugin whose declared topology has a limb that does not reach the platform: limb 2's
// spherical joint ends on a body of its own instead of the platform.
#include "pkmcal/framework/plugin_api.h"

namespace {

using pkmcal::JointType;

pkmcal::MechanismType BrokenLimb() {
  pkmcal::MechanismType type;
  type.name = "test-broken-limb";
  type.num_actuators = 3;
  type.create = [](const pkmcal::ModelNode&, const std::optional<pkmcal::ModelNode>&) {
    return std::unique_ptr<pkmcal::Mechanism>();
  };
  pkmcal::Topology& topology = type.topology.emplace(3);
  topology.AddSerialLimb("limb 1",
                         {JointType::kPrismatic, JointType::kRevolute, JointType::kSpherical});
  topology.AddBody("limb 2 slider");
  topology.AddBody("limb 2 link");
  topology.AddBody("limb 2 stray");
  topology.AddJoint("limb 2 P", JointType::kPrismatic, "base", "limb 2 slider");
  topology.AddJoint("limb 2 R", JointType::kRevolute, "limb 2 slider", "limb 2 link");
  topology.AddJoint("limb 2 S", JointType::kSpherical, "limb 2 link", "limb 2 stray");
  topology.AddLimb("limb 2", {"limb 2 P", "limb 2 R", "limb 2 S"});
  topology.AddSerialLimb("limb 3",
                         {JointType::kPrismatic, JointType::kRevolute, JointType::kSpherical});
  return type;
}

}  // namespace

PKMCAL_REGISTER_MECHANISM_PLUGIN(BrokenLimb);
