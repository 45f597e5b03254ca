#pragma once
// The entry point of a mechanism plugin: a shared library that `pkmcal --plugin PATH` (or a
// folder on PKMCAL_PLUGIN_PATH) loads at run time.
//
// A plugin defines one C function, `pkmcal_plugin_descriptor`, that returns a
// PluginDescriptor: the plugin ABI version it was built for and the function that registers
// its mechanism types. It writes it with one line at namespace scope:
//
//   PKMCAL_REGISTER_MECHANISM_PLUGIN(MakeMyMechanismType);   // MechanismType MakeMy...();
//
// (several factories may be listed, separated by commas). The host checks the ABI version
// before it trusts anything else in the descriptor, then registers the types through
// MechanismRegistry::Register, which checks each type's topology (topology.h); a plugin's
// type must declare one. The host sets MechanismType::source to the plugin's path and keeps
// the library loaded while anything made from it exists. docs/plugin-guide.md walks through
// writing one.

#include <cstddef>

#include "pkmcal/framework/mechanism_registry.h"

namespace pkmcal {

/// The plugin ABI this framework implements. It changes whenever a change to the framework's
/// public types or the descriptor breaks plugins built before it. Version 2: actuator gains
/// (CalibrationOptions::gains, MechanismType::chain, ActuatedConstraint). Version 3: the
/// measurement's layout (reflector points boxed), constraints built on a PoseSeries, the
/// optional RowRangeEvaluation interface of constraints, limb-declared six-limb platforms.
inline constexpr int kPluginAbiVersion = 3;

/// The name of the entry point the host looks up.
inline constexpr const char* kPluginEntryPointName = "pkmcal_plugin_descriptor";

/// What the entry point returns. `abi_version` is the first member in every ABI version, so a
/// host reads it before it reads anything else.
struct PluginDescriptor {
  int abi_version;
  /// sizeof(MechanismType) in the plugin's build: a second guard against a plugin built
  /// against other framework headers that claim the same ABI version.
  std::size_t mechanism_type_size;
  /// Registers the plugin's mechanism types; may throw (pkmcal::Error and its kinds).
  void (*register_mechanisms)(MechanismRegistry& registry);
};

extern "C" {
/// The entry point's type.
using PluginEntryPoint = const PluginDescriptor* (*)();
}

namespace detail {
template <typename... Factories>
void RegisterMechanismTypes(MechanismRegistry& registry, Factories&&... make_type) {
  (registry.Register(make_type()), ...);
}
}  // namespace detail

}  // namespace pkmcal

/// Defines the plugin's entry point. Arguments: functions (or other callables) with no
/// arguments that return a pkmcal::MechanismType, registered in this order. Use once per
/// shared library, at namespace scope.
#define PKMCAL_REGISTER_MECHANISM_PLUGIN(...)                                         \
  extern "C" __attribute__((visibility("default"))) const ::pkmcal::PluginDescriptor* \
  pkmcal_plugin_descriptor() {                                                        \
    static const ::pkmcal::PluginDescriptor descriptor{                               \
        ::pkmcal::kPluginAbiVersion, sizeof(::pkmcal::MechanismType),                 \
        [](::pkmcal::MechanismRegistry& registry) {                                   \
          ::pkmcal::detail::RegisterMechanismTypes(registry, __VA_ARGS__);            \
        }};                                                                           \
    return &descriptor;                                                               \
  }                                                                                   \
  static_assert(true, "PKMCAL_REGISTER_MECHANISM_PLUGIN ends with a semicolon")
