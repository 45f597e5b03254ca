#pragma once
// Registers every built-in mechanism (3-PRS, ...) with a registry, explicitly.

#include "pkmcal/framework/mechanism_registry.h"

namespace pkmcal {

void RegisterBuiltinMechanisms(MechanismRegistry& registry);

}  // namespace pkmcal
