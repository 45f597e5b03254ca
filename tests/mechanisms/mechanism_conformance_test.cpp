// One conformance suite that every registered mechanism runs (OMPL's planner harness, for
// mechanisms): the installed kit (pkmcal/framework/conformance.h), whose checks are closure
// Jacobians against finite differences, IK(FK(q)) = q and FK(IK(T)) = T on the default grid,
// the identified model file read back, re-expression, perturbation and the plan's
// identifiability on simulated data. That the kit fails on faulty mechanisms is shown in
// tests/framework/conformance_test.cpp.
#include <algorithm>
#include <catch2/catch.hpp>

#include "pkmcal/framework/conformance.h"
#include "pkmcal/mechanisms/builtin_mechanisms.h"

using namespace pkmcal;

TEST_CASE("Mechanisms: every built-in passes the conformance kit", "[mechanism][conformance]") {
  MechanismRegistry registry;
  RegisterBuiltinMechanisms(registry);
  // The contract's built-ins, at least: a mechanism dropped from the registry is no pass.
  const std::vector<std::string> names = registry.Names();
  for (const char* expected :
       {"3-PRS", "3-RPS", "6-UPS", "linear-delta", "rotary-delta", "orthoglide"}) {
    CHECK(std::find(names.begin(), names.end(), expected) != names.end());
  }
  for (const std::string& name : names) {
    const ConformanceReport report = CheckMechanism(registry.Find(name));
    REQUIRE(report.checks.size() == 8);
    for (const ConformanceCheck& check : report.checks) {
      CAPTURE(name, check.Line());
      CHECK(check.passed);
      CHECK_FALSE(check.skipped);  // every built-in exposes its parameters
    }
    CHECK(report.passed());
    CHECK(report.failed().empty());
  }
}
