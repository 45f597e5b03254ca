#pragma once
// The NLopt optimizer adapter (written by the NLopt issue step).

#include "pkmcal/framework/optimizer_registry.h"

namespace pkmcal {

/// Registers the "nlopt:" family: nlopt:ALGORITHM for any local NLopt algorithm.
void RegisterNloptOptimizers(OptimizerRegistry& registry);

}  // namespace pkmcal
