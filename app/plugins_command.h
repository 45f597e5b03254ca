#pragma once
// `pkmcal plugins [--json]`: the registered mechanisms (built-in and loaded from plugins) and
// optimizers (contract section 3).

#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/framework/optimizer_registry.h"

namespace pkmcal::app {

struct PluginsOptions {
  bool json = false;
};
int RunPlugins(const MechanismRegistry& mechanisms, const OptimizerRegistry& optimizers,
               const PluginsOptions& options);

}  // namespace pkmcal::app
