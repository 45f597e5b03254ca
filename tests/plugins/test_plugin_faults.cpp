// A plugin of mechanisms with deliberate faults, for the conformance kit's tests
// (tests/cli/check_plugin_test.sh): each wraps a built-in mechanism (tests/support/
// wrapped_mechanism.h), which the plugin takes from the host executable that loads it.
//   faulty-jacobian  3-PRS with d(closure)/d(q1) of the wrong sign;
//   faulty-ik        3-PRS whose inverse kinematics is 0.1 mm off in q1;
//   faulty-plan      3-PRS whose plan has two offsets that only ever appear as their sum;
//   pss-delta        the linear delta, faithful, with its parallelograms declared as two
//                    spherical joints: a Gruebler count of 9 for 3 degrees of freedom.
#include "pkmcal/framework/plugin_api.h"
#include "pkmcal/mechanisms/builtin_mechanisms.h"
#include "support/wrapped_mechanism.h"

namespace {

using pkmcal::testing::Fault;

pkmcal::MechanismType Builtin(const std::string& name) {
  pkmcal::MechanismRegistry builtins;
  pkmcal::RegisterBuiltinMechanisms(builtins);
  return builtins.Find(name);
}

pkmcal::MechanismType FaultyJacobian() {
  return pkmcal::testing::WrappedType(Builtin("3-PRS"), "faulty-jacobian", Fault::kInputJacobian);
}
pkmcal::MechanismType FaultyInverse() {
  return pkmcal::testing::WrappedType(Builtin("3-PRS"), "faulty-ik", Fault::kInverse);
}
pkmcal::MechanismType FaultyPlan() {
  return pkmcal::testing::WrappedType(Builtin("3-PRS"), "faulty-plan", Fault::kStructural);
}
pkmcal::MechanismType PssDelta() {
  pkmcal::MechanismType type =
      pkmcal::testing::WrappedType(Builtin("linear-delta"), "pss-delta", Fault::kNone);
  type.topology.emplace(3);
  for (int k = 1; k <= 3; ++k) {
    type.topology->AddSerialLimb("limb " + std::to_string(k),
                                 {pkmcal::JointType::kPrismatic, pkmcal::JointType::kSpherical,
                                  pkmcal::JointType::kSpherical});
  }
  type.topology->DeclareMobilityException(
      9,
      "each S-S link spins idly about its own axis (3 freedoms that move nothing), and the "
      "parallelograms the S-S pairs stand for keep the platform from turning (3 more)");
  return type;
}

}  // namespace

PKMCAL_REGISTER_MECHANISM_PLUGIN(FaultyJacobian, FaultyInverse, FaultyPlan, PssDelta);
