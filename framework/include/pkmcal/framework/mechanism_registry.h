#pragma once
// The registry of mechanism types, by name. Built-in mechanisms are registered explicitly
// (pkmcal/mechanisms/builtin_mechanisms.h); plugins register through the same call.

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/model_node.h"
#include "pkmcal/framework/model_writer.h"
#include "pkmcal/framework/topology.h"

namespace pkmcal {

/// What a mechanism plugin registers.
struct MechanismType {
  std::string name;  ///< as in model files, e.g. "3-PRS"
  int num_actuators = 0;
  std::string source = "built-in";  ///< "built-in" or the plugin's path
  /// What files and block names call one limb: "limb" (limbs[k], limbK.gain) or "leg".
  /// CreateMechanism reads each limb's optional "gain" from the array "<chain>s" of the
  /// geometry it builds from (actuator_gains.h).
  std::string chain = "limb";
  /// Builds a machine from its model file's nominal parameters and, when present, its
  /// identified geometry. Throws InputError / InvalidValueError through ModelNode. (The
  /// actuator gains are the framework's: CreateMechanism adds them.)
  std::function<std::unique_ptr<Mechanism>(const ModelNode& nominal,
                                           const std::optional<ModelNode>& identified)>
      create;
  /// Writes the nominal parameters of the default design (for `pkmcal init`).
  std::function<void(ModelWriter& nominal)> write_default_nominal;
  /// The default half-range of every actuator input for simulation grids (m or rad).
  double default_input_range = 0.0;
  /// Bodies, joints and limbs (topology.h). Required: Register refuses a type without one
  /// and checks it (Topology::Check).
  std::optional<Topology> topology;
  /// For a plugin's type: keeps its shared library loaded while the type (or anything made
  /// from it) exists. Empty for built-in types.
  std::shared_ptr<const void> library;
};

class MechanismRegistry {
 public:
  /// Adds a type; throws UsageError if the name is taken or the type is incomplete, and
  /// TopologyError (naming the mechanism and the limb) if it declares no topology or one
  /// that fails Topology::Check.
  void Register(MechanismType type);
  /// The type of that name; throws UsageError listing the registered names if unknown.
  const MechanismType& Find(const std::string& name) const;
  bool Contains(const std::string& name) const;
  std::vector<std::string> Names() const;
  /// Every registered type, in the order of Names().
  std::vector<const MechanismType*> Types() const;

 private:
  std::map<std::string, MechanismType> types_;
};

class ModelFile;
/// Builds the machine a model file describes (identified geometry if present, else nominal),
/// as a GainedMechanism with the gains of that geometry's limbs (actuator_gains.h).
std::unique_ptr<Mechanism> CreateMechanism(const MechanismRegistry& registry,
                                           const ModelFile& model);

}  // namespace pkmcal
