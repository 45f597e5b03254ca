#include "pkmcal/mechanisms/builtin_mechanisms.h"

#include "pkmcal/mechanisms/linear_delta/linear_delta.h"
#include "pkmcal/mechanisms/orthoglide/orthoglide.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "pkmcal/mechanisms/rotary_delta/rotary_delta.h"
#include "pkmcal/mechanisms/rps3/rps3_mechanism.h"
#include "pkmcal/mechanisms/rus6/rus6.h"
#include "pkmcal/mechanisms/ups6/ups6_mechanism.h"

namespace pkmcal {

void RegisterBuiltinMechanisms(MechanismRegistry& registry) {
  registry.Register(prs3::Prs3MechanismType());
  registry.Register(rps3::Rps3MechanismType());
  registry.Register(ups6::Ups6MechanismType());
  registry.Register(linear_delta::LinearDeltaMechanismType());
  registry.Register(rotary_delta::RotaryDeltaMechanismType());
  registry.Register(orthoglide::OrthoglideMechanismType());
  registry.Register(rus6::Rus6MechanismType());
}

}  // namespace pkmcal
