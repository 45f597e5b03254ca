#include "pkmcal/plugins/nlopt_optimizer.h"

namespace pkmcal {

void RegisterNloptOptimizers(OptimizerRegistry&) {}

}  // namespace pkmcal
