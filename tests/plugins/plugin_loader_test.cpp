// Mechanism topologies and plugins: Topology::Check accepts the declared designs and refuses a
// limb that does not reach the platform, a wrong mobility and unjustified exceptions (counts
// by hand from M = 6 (N - 1 - J) + sum f); the registry checks the topology on Register; the
// loader refuses each kind of bad plugin with the file and the reason, registers a good one
// with its path, and keeps its library loaded while a machine made from it exists.
#include "pkmcal/plugins/plugin_loader.h"

#include <dlfcn.h>
#include <fmt/format.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/model_file.h"
#include "pkmcal/framework/plugin_api.h"
#include "pkmcal/framework/topology.h"
#include "pkmcal/mechanisms/builtin_mechanisms.h"

using namespace pkmcal;
using Catch::Matchers::Contains;

namespace {

const std::vector<JointType> kPRS = {JointType::kPrismatic, JointType::kRevolute,
                                     JointType::kSpherical};

Topology ThreeLimbs(int dof, const std::vector<JointType>& limb3 = kPRS) {
  Topology topology(dof);
  topology.AddSerialLimb("limb 1", kPRS);
  topology.AddSerialLimb("limb 2", kPRS);
  topology.AddSerialLimb("limb 3", limb3);
  return topology;
}

std::string Message(const Topology& topology) {
  try {
    topology.Check();
  } catch (const TopologyError& e) {
    return e.what();
  }
  return "";
}

std::string Plugin(const std::string& name) {
  // Appended in place: GCC 12 at -O1 flags the temporaries of a chain of operator+ with a
  // false -Warray-bounds (an error in CI) in some unity batches.
  std::string path = PKMCAL_TEST_PLUGIN_DIR;
  path.append("/").append(name).append(".so");
  return path;
}

std::string LoadError(MechanismRegistry& registry, const std::string& path) {
  try {
    LoadMechanismPlugin(registry, path);
  } catch (const PluginError& e) {
    return e.what();
  }
  return "";
}

bool IsLoaded(const std::string& path) {
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (handle) dlclose(handle);
  return handle != nullptr;
}

struct TempFolder {
  std::filesystem::path path;
  TempFolder() {
    path = std::filesystem::temp_directory_path() /
           ("pkmcal-plugin-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
  }
  ~TempFolder() { std::filesystem::remove_all(path); }
};

}  // namespace

TEST_CASE("Topology: the 3-PRS counts 8 bodies, 9 joints and mobility 3", "[topology]") {
  const Topology topology = ThreeLimbs(3);
  CHECK(topology.bodies().size() == 8);  // base, 3 sliders, 3 links, platform
  CHECK(topology.joints().size() == 9);
  CHECK(topology.GrueblerKutzbachMobility() == 6 * (8 - 1 - 9) + 3 * (1 + 1 + 3));
  CHECK(topology.GrueblerKutzbachMobility() == 3);
  CHECK(topology.IndependentLoops() == 2);
  CHECK_NOTHROW(topology.Check());
  CHECK(topology.Summary() == "8 bodies, 9 joints, 3 limbs (P-R-S x3), mobility 3");
}

TEST_CASE("Topology: the 3-RPS and 6-UPS counts give 3 and 6", "[topology]") {
  Topology rps(3);
  for (const char* limb : {"leg 1", "leg 2", "leg 3"}) {
    rps.AddSerialLimb(limb, {JointType::kRevolute, JointType::kPrismatic, JointType::kSpherical});
  }
  CHECK(rps.GrueblerKutzbachMobility() == 6 * (8 - 1 - 9) + 3 * (1 + 1 + 3));
  CHECK_NOTHROW(rps.Check());
  Topology ups(6);
  for (int k = 1; k <= 6; ++k) {
    ups.AddSerialLimb("leg " + std::to_string(k),
                      {JointType::kUniversal, JointType::kPrismatic, JointType::kSpherical});
  }
  CHECK(ups.bodies().size() == 14);
  CHECK(ups.GrueblerKutzbachMobility() == 6 * (14 - 1 - 18) + 6 * (2 + 1 + 3));
  CHECK_NOTHROW(ups.Check());
}

TEST_CASE("Topology: a limb that does not reach the platform is refused, naming the limb",
          "[topology]") {
  Topology topology(3);
  topology.AddSerialLimb("limb 1", kPRS);
  topology.AddSerialLimb("limb 3", kPRS);
  topology.AddBody("slider 2");
  topology.AddBody("link 2");
  topology.AddBody("stray");
  topology.AddJoint("P2", JointType::kPrismatic, "base", "slider 2");
  topology.AddJoint("R2", JointType::kRevolute, "slider 2", "link 2");
  topology.AddJoint("S2", JointType::kSpherical, "link 2", "stray");
  topology.AddLimb("limb 2", {"P2", "R2", "S2"});
  const std::string message = Message(topology);
  CHECK_THAT(message, Contains("limb 'limb 2'"));
  CHECK_THAT(message, Contains("ends at body 'stray'"));
  CHECK_THAT(message, Contains("does not reach the platform"));
}

TEST_CASE("Topology: a chain out of order, from elsewhere or through a body twice is refused",
          "[topology]") {
  Topology topology(3);
  topology.AddSerialLimb("limb 1", kPRS);
  topology.AddSerialLimb("limb 2", kPRS);
  topology.AddBody("slider 3");
  topology.AddBody("link 3");
  topology.AddJoint("P3", JointType::kPrismatic, "base", "slider 3");
  topology.AddJoint("R3", JointType::kRevolute, "slider 3", "link 3");
  topology.AddJoint("S3", JointType::kSpherical, "link 3", "platform");
  SECTION("out of order") {
    topology.AddLimb("limb 3", {"P3", "S3", "R3"});
    CHECK_THAT(Message(topology), Contains("limb 'limb 3': joint 2 'S3' does not touch body "
                                           "'slider 3'"));
  }
  SECTION("not from the base") {
    topology.AddLimb("limb 3", {"R3", "S3"});
    CHECK_THAT(Message(topology), Contains("limb 'limb 3': joint 1 'R3' does not touch body "
                                           "'base'"));
  }
  SECTION("a joint of another limb") {
    topology.AddLimb("limb 3", {"limb 1 P1", "P3"});
    CHECK_THAT(Message(topology), Contains("limb 'limb 3': joint 'limb 1 P1' is also in limb "
                                           "'limb 1'"));
  }
  SECTION("an undeclared joint") {
    topology.AddLimb("limb 3", {"P3", "R3", "S4"});
    CHECK_THAT(Message(topology), Contains("limb 'limb 3': joint 'S4' is not declared"));
  }
}

TEST_CASE("Topology: undeclared, unconnected and self-connected bodies are refused", "[topology]") {
  Topology topology = ThreeLimbs(3);
  SECTION("unknown body") {
    topology.AddJoint("J", JointType::kRevolute, "base", "nowhere");
    CHECK_THAT(Message(topology), Contains("joint 'J' connects body 'nowhere', which is not"));
  }
  SECTION("unconnected body") {
    topology.AddBody("loose");
    CHECK_THAT(Message(topology), Contains("body 'loose' is not connected to the base"));
  }
  SECTION("two limbs of one name") {
    topology.AddLimb("limb 2", {});
    CHECK_THAT(Message(topology), Contains("two limbs are named 'limb 2'"));
  }
  SECTION("self loop") {
    topology.AddJoint("J", JointType::kRevolute, "platform", "platform");
    CHECK_THAT(Message(topology), Contains("joint 'J' connects body 'platform' to itself"));
  }
}

TEST_CASE("Topology: a mobility other than the declared degrees of freedom is refused",
          "[topology]") {
  SECTION("a universal joint where the revolute should be: M = 6 (8 - 1 - 9) + 16 = 4") {
    const Topology topology =
        ThreeLimbs(3, {JointType::kPrismatic, JointType::kUniversal, JointType::kSpherical});
    CHECK(topology.GrueblerKutzbachMobility() == 4);
    const std::string message = Message(topology);
    CHECK_THAT(message, Contains("= 4 differs from the 3 declared degrees of freedom"));
    CHECK_THAT(message, Contains("limb 'limb 3' P-U-S (6 freedoms"));
    CHECK_THAT(message, Contains("limb 'limb 1' P-R-S (5 freedoms"));
  }
  SECTION("declared 6 degrees of freedom for the 3-PRS") {
    CHECK_THAT(Message(ThreeLimbs(6)), Contains("= 3 differs from the 6 declared"));
  }
  SECTION("degrees of freedom out of 1..6") {
    CHECK_THAT(Message(ThreeLimbs(7)), Contains("1 to 6 degrees of freedom, 7 are declared"));
  }
}

TEST_CASE("Topology: a justified over-constrained exception is accepted, unjustified ones not",
          "[topology]") {
  // The planar 3-RRR modelled spatially: every axis vertical. N = 8, J = 9 revolute joints:
  // M = 6 (8 - 1 - 9) + 9 = -3, while the planar count 3 (N - 1 - J) + 9 = 3 is its mobility.
  Topology planar(3);
  for (const char* limb : {"limb 1", "limb 2", "limb 3"}) {
    planar.AddSerialLimb(limb, {JointType::kRevolute, JointType::kRevolute, JointType::kRevolute});
  }
  REQUIRE(planar.GrueblerKutzbachMobility() == -3);
  CHECK_THAT(Message(planar), Contains("differs from the 3 declared"));
  SECTION("justified") {
    planar.DeclareMobilityException(-3, "all revolute axes are parallel: a planar mechanism");
    CHECK_NOTHROW(planar.Check());
    REQUIRE(planar.mobility_exception());
    CHECK(planar.mobility_exception()->reason ==
          "all revolute axes are parallel: a planar "
          "mechanism");
  }
  SECTION("for another count") {
    planar.DeclareMobilityException(-2, "all revolute axes are parallel");
    CHECK_THAT(Message(planar),
               Contains("declared for a Gruebler-Kutzbach count of -2, but the count is -3"));
  }
  SECTION("without a reason") {
    planar.DeclareMobilityException(-3, "");
    CHECK_THAT(Message(planar), Contains("needs a reason"));
  }
}

TEST_CASE("MechanismRegistry: Register refuses a bad topology, naming mechanism and limb",
          "[topology][registry]") {
  MechanismRegistry registry;
  MechanismType type;
  type.name = "test-3-PUS";
  type.num_actuators = 3;
  type.create = [](const ModelNode&, const std::optional<ModelNode>&) {
    return std::unique_ptr<Mechanism>();
  };
  type.topology =
      ThreeLimbs(3, {JointType::kPrismatic, JointType::kUniversal, JointType::kSpherical});
  try {
    registry.Register(type);
    FAIL("registered");
  } catch (const TopologyError& e) {
    CHECK_THAT(e.what(), Contains("mechanism 'test-3-PUS': topology:"));
    CHECK_THAT(e.what(), Contains("limb 'limb 3' P-U-S"));
  }
  CHECK_FALSE(registry.Contains("test-3-PUS"));
  type.topology = ThreeLimbs(3);
  registry.Register(type);
  CHECK(registry.Contains("test-3-PUS"));
}

TEST_CASE("MechanismRegistry: a type without a topology is refused", "[topology][registry]") {
  MechanismRegistry registry;
  MechanismType type;
  type.name = "test-no-topology";
  type.num_actuators = 3;
  type.create = [](const ModelNode&, const std::optional<ModelNode>&) {
    return std::unique_ptr<Mechanism>();
  };
  CHECK_THROWS_WITH(registry.Register(type),
                    Contains("mechanism 'test-no-topology' declares no topology"));
}

TEST_CASE("MechanismRegistry: every built-in declares a topology that passes its check",
          "[topology][registry]") {
  MechanismRegistry registry;
  REQUIRE_NOTHROW(RegisterBuiltinMechanisms(registry));
  for (const MechanismType* type : registry.Types()) {
    CAPTURE(type->name);
    REQUIRE(type->topology);
    CHECK_FALSE(type->topology->mobility_exception());
    CHECK(type->topology->GrueblerKutzbachMobility() == type->topology->degrees_of_freedom());
    CHECK(type->source == "built-in");
    CHECK_FALSE(type->library);
  }
  CHECK(registry.Find("3-PRS").topology->Summary() ==
        "8 bodies, 9 joints, 3 limbs (P-R-S x3), mobility 3");
}

TEST_CASE("PluginLoader: each kind of bad plugin is refused with the file and the reason",
          "[plugins]") {
  MechanismRegistry registry;
  RegisterBuiltinMechanisms(registry);
  const std::vector<std::string> before = registry.Names();
  TempFolder folder;

  SECTION("a text file named .so") {
    const std::string path = (folder.path / "text.so").string();
    std::ofstream(path) << "not a library\n";
    const std::string message = LoadError(registry, path);
    CHECK_THAT(message, Contains("plugin " + path + ": cannot be loaded as a shared library"));
  }
  SECTION("a missing file") {
    const std::string path = (folder.path / "missing.so").string();
    CHECK_THAT(LoadError(registry, path), Contains("plugin " + path + ": no such file"));
  }
  SECTION("a library without the entry point") {
    const std::string path = Plugin("pkmcal_test_plugin_no_entry");
    CHECK_THAT(LoadError(registry, path), Contains("plugin " + path +
                                                   ": not a pkmcal plugin: it has no entry point "
                                                   "'pkmcal_plugin_descriptor'"));
  }
  SECTION("another ABI version") {
    const std::string path = Plugin("pkmcal_test_plugin_other_abi");
    CHECK_THAT(LoadError(registry, path),
               Contains(fmt::format("plugin {}: built for pkmcal plugin ABI version {}, but this "
                                    "pkmcal implements version {}",
                                    path, kPluginAbiVersion + 1, kPluginAbiVersion)));
  }
  SECTION("an older ABI version (catches a guard that refuses only newer versions)") {
    // Version 3 changed the measurement's layout and the constraints' pose storage: a plugin
    // built before (version 2) is refused.
    CHECK(kPluginAbiVersion == 3);
    const std::string path = Plugin("pkmcal_test_plugin_older_abi");
    CHECK(LoadError(registry, path) ==
          fmt::format("plugin {}: built for pkmcal plugin ABI version {}, but this pkmcal "
                      "implements version {}: rebuild the plugin against this pkmcal",
                      path, kPluginAbiVersion - 1, kPluginAbiVersion));
  }
  SECTION("the same ABI version but another MechanismType size (catches a missing size guard)") {
    const std::string path = Plugin("pkmcal_test_plugin_other_type_size");
    CHECK(LoadError(registry, path) ==
          fmt::format("plugin {}: built against other pkmcal headers (MechanismType of {} bytes "
                      "there, {} here) with the same plugin ABI version {}: rebuild the plugin "
                      "against this pkmcal",
                      path, sizeof(MechanismType) + 8, sizeof(MechanismType), kPluginAbiVersion));
  }
  SECTION("a name already taken") {
    const std::string path = Plugin("pkmcal_test_plugin_duplicate");
    CHECK_THAT(LoadError(registry, path), Contains("plugin " + path +
                                                   ": mechanism '3-PRS' is already registered (by "
                                                   "built-in)"));
    CHECK(registry.Find("3-PRS").source == "built-in");
  }
  SECTION("a topology whose limb does not reach the platform") {
    const std::string path = Plugin("pkmcal_test_plugin_bad_topology");
    const std::string message = LoadError(registry, path);
    CHECK_THAT(message, Contains("plugin " + path +
                                 ": registration failed: mechanism "
                                 "'test-broken-limb': topology: limb 'limb 2'"));
    CHECK_THAT(message, Contains("does not reach the platform"));
  }
  CHECK(registry.Names() == before);
}

TEST_CASE("PluginLoader: a plugin registers with its path, and its machines keep it loaded",
          "[plugins]") {
  const std::string path = Plugin("pkmcal_test_plugin_6pus");
  std::unique_ptr<Mechanism> machine;
  {
    MechanismRegistry registry;
    RegisterBuiltinMechanisms(registry);
    LoadMechanismPlugin(registry, path);
    LoadMechanismPlugin(registry, path);  // the same file again: loaded once
    const MechanismType& type = registry.Find("6-PUS");
    CHECK(type.source == std::filesystem::absolute(path).lexically_normal().string());
    CHECK(type.num_actuators == 6);
    CHECK(type.chain == "leg");  // its files' "legs" carry the gains (docs/gains.md)
    REQUIRE(type.topology);
    CHECK(type.topology->Summary() == "14 bodies, 18 joints, 6 limbs (P-U-S x6), mobility 6");
    ModelWriter nominal;
    type.write_default_nominal(nominal);
    machine = CreateMechanism(registry, ModelFile::Create("6-PUS", std::move(nominal)));
    REQUIRE(IsLoaded(path));
  }
  // The registry is gone; the machine still runs the plugin's code.
  REQUIRE(IsLoaded(path));
  const ForwardKinematicsResult home = SolveForwardKinematics(*machine, Eigen::VectorXd::Zero(6));
  REQUIRE(home.converged());
  // Home: R = I and every link spans the rail-to-joint gap of the default design (radii 0.5,
  // 0.3, half angles 0.2618, so 60deg - 2 (0.2618) apart): the height is sqrt(l^2 - gap^2).
  const double gap2 = 0.25 + 0.09 - 0.3 * std::cos(M_PI / 3.0 - 2 * 0.2618);
  CHECK(home.pose.position.z() == Approx(std::sqrt(0.25 - gap2)).epsilon(1e-12));
  CHECK(home.pose.position.head<2>().norm() < 1e-12);
  RandomStream random(3);
  std::unique_ptr<Mechanism> perturbed = machine->Perturbed(1e-3, random);
  machine.reset();
  CHECK(perturbed->name() == "6-PUS");
  REQUIRE(IsLoaded(path));
  perturbed.reset();
}

TEST_CASE("PluginLoader: the search path loads every .so of its folders, skips missing ones",
          "[plugins]") {
  TempFolder folder;
  const std::filesystem::path plugins = folder.path / "plugins";
  std::filesystem::create_directories(plugins);
  std::filesystem::copy_file(Plugin("pkmcal_test_plugin_6pus"), plugins / "6pus.so");
  std::ofstream(plugins / "README.txt") << "not a library, not loaded\n";
  MechanismRegistry registry;
  RegisterBuiltinMechanisms(registry);
  LoadMechanismPluginsFromSearchPath(
      registry, "::" + (folder.path / "missing").string() + ":" + plugins.string() + ":");
  REQUIRE(registry.Contains("6-PUS"));
  CHECK(registry.Find("6-PUS").source == (plugins / "6pus.so").string());

  MechanismRegistry other;
  std::ofstream(folder.path / "file") << "x";
  try {
    LoadMechanismPluginsFromSearchPath(other, (folder.path / "file").string());
    FAIL("accepted a file as a folder");
  } catch (const PluginError& e) {
    CHECK_THAT(e.what(), Contains("PKMCAL_PLUGIN_PATH: '" + (folder.path / "file").string() +
                                  "' is not a folder"));
  }
}
