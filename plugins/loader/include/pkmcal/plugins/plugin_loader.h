#pragma once
// Loads mechanism plugins (plugin_api.h) from shared libraries into a MechanismRegistry:
// `pkmcal --plugin PATH` and the folders of PKMCAL_PLUGIN_PATH.
//
// A plugin loads whole or not at all. Refused, with a one-line PluginError that names the
// file and says why: a file that is missing or is not a shared library, a library without the
// entry point (not a pkmcal plugin), a plugin built for another plugin ABI version, and a
// plugin whose registration fails (a name already taken, a type without a topology or with
// one that fails Topology::Check: MechanismRegistry::Register; anything the plugin throws).
//
// Lifetime: every type a plugin registers holds the library (MechanismType::library), and
// every Mechanism made from such a type holds it too, so the library is unloaded (dlclose)
// only after the registry and every machine made from it are gone.

#include <string>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/mechanism_registry.h"

namespace pkmcal {

/// A plugin that cannot be loaded: exit status 1 on the command line.
class PluginError : public Error {
 public:
  using Error::Error;
};

/// The environment variable naming plugin folders (colon-separated).
inline constexpr const char* kPluginPathVariable = "PKMCAL_PLUGIN_PATH";

/// Loads the plugin at `path` and registers its types with source = the plugin's absolute
/// path. A file already loaded into `registry` (under any path) is not loaded again.
void LoadMechanismPlugin(MechanismRegistry& registry, const std::string& path);

/// Loads every shared library ("*.so", by name in each folder) of each folder in
/// `search_path` (colon-separated, in order). Empty entries and folders that do not exist are
/// skipped, as in PATH; an entry that exists but is not a folder is a PluginError.
void LoadMechanismPluginsFromSearchPath(MechanismRegistry& registry,
                                        const std::string& search_path);

}  // namespace pkmcal
