#include "pkmcal/plugins/plugin_loader.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <vector>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/plugin_api.h"

namespace pkmcal {
namespace {

namespace fs = std::filesystem;

// Every call into a plugin's code goes through here. The framework's own errors (a bad model
// file, a usage error) pass as they are: their messages name what is wrong. Anything else a
// plugin throws, a std::exception or not (`throw 7`), becomes one PluginError naming the
// plugin's file: without this, an exception of no std type ends the process in std::terminate.
template <typename Call>
decltype(auto) IntoPlugin(const std::string& source, const char* what, Call&& call) {
  try {
    return call();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw PluginError(fmt::format("plugin {}: {} failed: {}", source, what, e.what()));
  } catch (...) {
    throw PluginError(fmt::format(
        "plugin {}: {} failed: it threw an exception that is not a std::exception", source, what));
  }
}

// A plugin type's own code (its factories) and the library they live in. The type is declared
// after the library, so it is destroyed first: the std::function objects that the plugin made
// run their destructors while its code is still mapped.
struct PluginTypeCode {
  std::shared_ptr<void> library;
  MechanismType type;
};

// A machine made by a plugin, holding the plugin's library for as long as it lives. Forwards
// every virtual of Mechanism; machines it returns are wrapped in turn.
class PluginMechanism final : public Mechanism {
 public:
  PluginMechanism(std::shared_ptr<const void> library, std::string source,
                  std::unique_ptr<Mechanism> machine)
      : library_(std::move(library)), source_(std::move(source)), machine_(std::move(machine)) {}

  std::string name() const override {
    return IntoPlugin(source_, "name", [&] { return machine_->name(); });
  }
  int num_actuators() const override {
    return IntoPlugin(source_, "num_actuators", [&] { return machine_->num_actuators(); });
  }
  void EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians) const override {
    IntoPlugin(source_, "EvaluateClosure",
               [&] { machine_->EvaluateClosure(inputs, pose, c, jacobians); });
  }
  Pose InitialGuess(const Eigen::VectorXd& inputs) const override {
    return IntoPlugin(source_, "InitialGuess", [&] { return machine_->InitialGuess(inputs); });
  }
  bool InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const override {
    return IntoPlugin(source_, "InWorkingAssemblyMode",
                      [&] { return machine_->InWorkingAssemblyMode(inputs, pose); });
  }
  std::vector<std::string> IndependentCoordinates() const override {
    return IntoPlugin(source_, "IndependentCoordinates",
                      [&] { return machine_->IndependentCoordinates(); });
  }
  Eigen::VectorXd IndependentCoordinatesOf(const Pose& pose) const override {
    return IntoPlugin(source_, "IndependentCoordinatesOf",
                      [&] { return machine_->IndependentCoordinatesOf(pose); });
  }
  std::optional<Pose> CompletePose(const Eigen::VectorXd& independent,
                                   std::string* why) const override {
    return IntoPlugin(source_, "CompletePose",
                      [&] { return machine_->CompletePose(independent, why); });
  }
  InverseKinematicsResult InverseKinematics(const Pose& pose) const override {
    return IntoPlugin(source_, "InverseKinematics",
                      [&] { return machine_->InverseKinematics(pose); });
  }
  void WriteIdentified(ModelWriter& identified) const override {
    IntoPlugin(source_, "WriteIdentified", [&] { machine_->WriteIdentified(identified); });
  }
  std::unique_ptr<Mechanism> ReExpressed(const Pose& base_frame,
                                         const Pose& tool_frame) const override {
    return IntoPlugin(source_, "ReExpressed",
                      [&] { return Wrap(machine_->ReExpressed(base_frame, tool_frame)); });
  }
  std::unique_ptr<Mechanism> Perturbed(double scale, RandomStream& random) const override {
    return IntoPlugin(source_, "Perturbed",
                      [&] { return Wrap(machine_->Perturbed(scale, random)); });
  }
  std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(
      std::shared_ptr<const MeasurementSet> data,
      const CalibrationOptions& options) const override {
    std::unique_ptr<CalibrationPlan> plan = IntoPlugin(source_, "MakeCalibrationPlan", [&] {
      return machine_->MakeCalibrationPlan(std::move(data), options);
    });
    return plan ? Guarded(*plan) : nullptr;
  }
  std::unique_ptr<Mechanism> WithParameters(const ParameterStore& parameters) const override {
    return IntoPlugin(source_, "WithParameters",
                      [&] { return Wrap(machine_->WithParameters(parameters)); });
  }
  std::unique_ptr<ParameterStore> Parameters() const override {
    return IntoPlugin(source_, "Parameters", [&] { return machine_->Parameters(); });
  }
  Eigen::MatrixXd ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                           const Pose& pose) const override {
    return IntoPlugin(source_, "ClosureParameterJacobian",
                      [&] { return machine_->ClosureParameterJacobian(inputs, pose); });
  }
  double PlatformRadius() const override {
    return IntoPlugin(source_, "PlatformRadius", [&] { return machine_->PlatformRadius(); });
  }
  double BaseRadius() const override {
    return IntoPlugin(source_, "BaseRadius", [&] { return machine_->BaseRadius(); });
  }

 private:
  // The same plan, with the plugin's stage builders and write-backs called through
  // IntoPlugin (RunPlan calls them, on the pool's threads too), each holding the library.
  std::unique_ptr<CalibrationPlan> Guarded(const CalibrationPlan& plan) const {
    auto guarded = std::make_unique<CalibrationPlan>();
    for (const std::string& name : plan.initial().Names()) {
      guarded->initial().Put(plan.initial().Get(name));
    }
    for (const Stage& stage : plan.stages()) {
      Stage copy = stage;
      copy.build = [library = library_, source = source_, name = stage.name,
                    build = stage.build](const ParameterStore& parameters) {
        const std::string what = fmt::format("the builder of stage '{}'", name);
        std::vector<SubProblem> parts =
            IntoPlugin(source, what.c_str(), [&] { return build(parameters); });
        for (SubProblem& part : parts) {
          if (!part.write_back) continue;
          part.write_back = [library, source, name, write_back = std::move(part.write_back)](
                                const ParameterStore& solved, ParameterStore& parameters) {
            const std::string what = fmt::format("the write-back of stage '{}'", name);
            IntoPlugin(source, what.c_str(), [&] { write_back(solved, parameters); });
          };
        }
        return parts;
      };
      guarded->AddStage(std::move(copy));
    }
    return guarded;
  }

  std::unique_ptr<Mechanism> Wrap(std::unique_ptr<Mechanism> machine) const {
    if (!machine) return nullptr;
    return std::make_unique<PluginMechanism>(library_, source_, std::move(machine));
  }

  // Declared first: destroyed after the machine, whose code is the plugin's.
  std::shared_ptr<const void> library_;
  std::string source_;  // the plugin's path, for messages
  std::unique_ptr<Mechanism> machine_;
};

// The type the host registers for a plugin's type: the same description, with factories of
// the host's own that hold the plugin's code (and through it the library).
MechanismType HostType(std::shared_ptr<const PluginTypeCode> code, const std::string& source) {
  const MechanismType& plugin = code->type;
  MechanismType type;
  type.name = plugin.name;
  type.num_actuators = plugin.num_actuators;
  type.source = source;
  type.default_input_range = plugin.default_input_range;
  type.topology = plugin.topology;
  type.chain = plugin.chain;
  type.create = [code](const ModelNode& nominal, const std::optional<ModelNode>& identified) {
    std::unique_ptr<Mechanism> machine = IntoPlugin(code->type.source, "mechanism factory", [&] {
      return code->type.create(nominal, identified);
    });
    if (!machine) {
      throw Error(fmt::format("{}: the factory of mechanism '{}' made no machine",
                              code->type.source, code->type.name));
    }
    return std::unique_ptr<Mechanism>(
        std::make_unique<PluginMechanism>(code, code->type.source, std::move(machine)));
  };
  if (plugin.write_default_nominal) {
    type.write_default_nominal = [code](ModelWriter& nominal) {
      IntoPlugin(code->type.source, "default nominal writer",
                 [&] { code->type.write_default_nominal(nominal); });
    };
  }
  type.library = std::move(code);
  return type;
}

// dlerror() text usually starts with the path it was given: drop it, the message names it.
std::string LoaderMessage(const std::string& absolute) {
  const char* error = dlerror();
  std::string text = error ? error : "unknown error";
  if (text.rfind(absolute + ": ", 0) == 0) text.erase(0, absolute.size() + 2);
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

bool AlreadyLoaded(const MechanismRegistry& registry, const fs::path& file) {
  for (const MechanismType* type : registry.Types()) {
    if (!type->library) continue;
    std::error_code ec;
    if (fs::equivalent(type->source, file, ec)) return true;
  }
  return false;
}

}  // namespace

void LoadMechanismPlugin(MechanismRegistry& registry, const std::string& path) {
  const std::string where = fmt::format("plugin {}", path);
  std::error_code ec;
  const fs::path file = fs::absolute(path, ec).lexically_normal();
  const fs::file_status status = fs::status(file, ec);
  if (!fs::exists(status)) throw PluginError(fmt::format("{}: no such file", where));
  if (!fs::is_regular_file(status)) {
    throw PluginError(fmt::format("{}: not a regular file (a shared library is)", where));
  }
  if (AlreadyLoaded(registry, file)) return;
  const std::string absolute = file.string();

  dlerror();
  void* handle = dlopen(absolute.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    throw PluginError(fmt::format("{}: cannot be loaded as a shared library: {}", where,
                                  LoaderMessage(absolute)));
  }
  // Declared before anything made from the library: destroyed after it.
  std::shared_ptr<void> library(handle, [](void* h) { dlclose(h); });

  dlerror();
  void* symbol = dlsym(handle, kPluginEntryPointName);
  if (!symbol) {
    throw PluginError(
        fmt::format("{}: not a pkmcal plugin: it has no entry point '{}' (a plugin defines it with "
                    "PKMCAL_REGISTER_MECHANISM_PLUGIN, pkmcal/framework/plugin_api.h)",
                    where, kPluginEntryPointName));
  }
  const auto entry = reinterpret_cast<PluginEntryPoint>(symbol);
  const PluginDescriptor* descriptor = nullptr;
  try {
    descriptor = entry();
  } catch (const std::exception& e) {
    throw PluginError(fmt::format("{}: its entry point failed: {}", where, e.what()));
  } catch (...) {
    throw PluginError(
        fmt::format("{}: its entry point threw an exception that is not a std::exception", where));
  }
  if (!descriptor)
    throw PluginError(fmt::format("{}: its entry point returned no descriptor", where));
  if (descriptor->abi_version != kPluginAbiVersion) {
    throw PluginError(fmt::format(
        "{}: built for pkmcal plugin ABI version {}, but this pkmcal implements version {}: "
        "rebuild the plugin against this pkmcal",
        where, descriptor->abi_version, kPluginAbiVersion));
  }
  if (descriptor->mechanism_type_size != sizeof(MechanismType)) {
    throw PluginError(fmt::format(
        "{}: built against other pkmcal headers (MechanismType of {} bytes there, {} here) "
        "with the same plugin ABI version {}: rebuild the plugin against this pkmcal",
        where, descriptor->mechanism_type_size, sizeof(MechanismType), kPluginAbiVersion));
  }
  if (!descriptor->register_mechanisms) {
    throw PluginError(fmt::format("{}: its descriptor has no registration function", where));
  }

  // Register into a registry of the plugin's own first: all its types or none reach
  // `registry`. Register checks each type (its topology included).
  MechanismRegistry staged;
  try {
    descriptor->register_mechanisms(staged);
  } catch (const std::exception& e) {
    throw PluginError(fmt::format("{}: registration failed: {}", where, e.what()));
  } catch (...) {
    throw PluginError(fmt::format(
        "{}: registration failed: it threw an exception that is not a std::exception", where));
  }
  const std::vector<const MechanismType*> types = staged.Types();
  if (types.empty()) throw PluginError(fmt::format("{}: registers no mechanism type", where));
  for (const MechanismType* type : types) {
    if (registry.Contains(type->name)) {
      throw PluginError(fmt::format("{}: mechanism '{}' is already registered (by {})", where,
                                    type->name, registry.Find(type->name).source));
    }
  }
  for (const MechanismType* type : types) {
    auto code = std::make_shared<PluginTypeCode>(PluginTypeCode{library, *type});
    code->type.source = absolute;
    registry.Register(HostType(std::move(code), absolute));
  }
}

void LoadMechanismPluginsFromSearchPath(MechanismRegistry& registry,
                                        const std::string& search_path) {
  size_t start = 0;
  while (start <= search_path.size()) {
    const size_t colon = search_path.find(':', start);
    const std::string folder =
        search_path.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    start = colon == std::string::npos ? search_path.size() + 1 : colon + 1;
    if (folder.empty()) continue;
    std::error_code ec;
    const fs::file_status status = fs::status(folder, ec);
    if (!fs::exists(status)) continue;
    if (!fs::is_directory(status)) {
      throw PluginError(fmt::format("{}: '{}' is not a folder", kPluginPathVariable, folder));
    }
    std::vector<fs::path> libraries;
    for (const fs::directory_entry& entry : fs::directory_iterator(folder, ec)) {
      if (entry.path().extension() == ".so" && !fs::is_directory(entry.status())) {
        libraries.push_back(entry.path());
      }
    }
    if (ec) {
      throw PluginError(fmt::format("{}: cannot list folder '{}': {}", kPluginPathVariable, folder,
                                    ec.message()));
    }
    std::sort(libraries.begin(), libraries.end());
    for (const fs::path& library : libraries) LoadMechanismPlugin(registry, library.string());
  }
}

}  // namespace pkmcal
