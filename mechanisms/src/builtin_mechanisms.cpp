#include "pkmcal/mechanisms/builtin_mechanisms.h"

#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"

namespace pkmcal {

void RegisterBuiltinMechanisms(MechanismRegistry& registry) {
  registry.Register(prs3::Prs3MechanismType());
}

}  // namespace pkmcal
