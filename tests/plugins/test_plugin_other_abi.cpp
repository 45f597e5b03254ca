// A plugin built for another plugin ABI version: the host must refuse it before it calls
// anything in the descriptor.
#include <cstdlib>

#include "pkmcal/framework/plugin_api.h"

extern "C" __attribute__((visibility("default"))) const pkmcal::PluginDescriptor*
pkmcal_plugin_descriptor() {
  static const pkmcal::PluginDescriptor descriptor{
      pkmcal::kPluginAbiVersion + 1, sizeof(pkmcal::MechanismType),
      [](pkmcal::MechanismRegistry&) { std::abort(); }};
  return &descriptor;
}
