#include "pkmcal/framework/model_file.h"

#include <catch2/catch.hpp>
#include <string>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/mechanisms/builtin_mechanisms.h"
#include "support/test_machines.h"

using namespace pkmcal;

namespace {

const char* kNominal = R"({
  "mechanism": "3-PRS",
  "nominal": {"base_radius": 0.314, "platform_radius": 0.2,
              "link_length": 0.514, "home_height": 0.30},
  "provenance": {"by": "a test"}
})";

std::string ErrorOf(const std::string& text) {
  MechanismRegistry registry;
  RegisterBuiltinMechanisms(registry);
  try {
    CreateMechanism(registry, ModelFile::Parse(text, "m.json"));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("Model file: a written identified model reads back to the same kinematics") {
  MechanismRegistry registry;
  RegisterBuiltinMechanisms(registry);
  const ModelFile nominal = ModelFile::Parse(kNominal, "m.json");
  const prs3::Prs3Mechanism truth(testing::PerturbedGeometry());
  ModelWriter identified;
  truth.WriteIdentified(identified);
  const ModelFile written = nominal.WithIdentified(std::move(identified));
  const ModelFile back = ModelFile::Parse(written.Format(), "back.json");
  CHECK(back.Format().find("provenance") != std::string::npos);  // other keys kept
  const std::unique_ptr<Mechanism> read = CreateMechanism(registry, back);
  for (const Eigen::VectorXd& q : testing::SeedGrid()) {
    const ForwardKinematicsResult a = SolveForwardKinematics(truth, q);
    const ForwardKinematicsResult b = SolveForwardKinematics(*read, q);
    REQUIRE(a.converged());
    REQUIRE(b.converged());
    CHECK((a.pose.position - b.pose.position).norm() <= 1e-12);
    CHECK((a.pose.rotation - b.pose.rotation).norm() <= 1e-12);
  }
}

TEST_CASE("Model file: errors name the file, line, column and path") {
  CHECK(ErrorOf("{\n  \"mechanism\": \"3-PRS\",\n  \"nominal\": {\"base_radius\": -0.3, "
                "\"platform_radius\": 0.2, \"link_length\": 0.5, \"home_height\": 0.3}}") ==
        "m.json:3:30: nominal.base_radius: must be positive (metres), is -0.3");
  CHECK(ErrorOf("{\n  \"mechanism\": \"3-PRS\",\n  \"nominal\": {\"base_radius\": 0.3,}}")
            .rfind("m.json:3:", 0) == 0);
  CHECK(ErrorOf("{\"mechanism\": \"3-PRS\", \"nominal\": {\"base_radius\": 0.3}}")
            .find("nominal: missing key 'platform_radius'") != std::string::npos);
  CHECK(ErrorOf("{\"nominal\": {}}").find("missing key 'mechanism'") != std::string::npos);
  CHECK_THROWS_AS(
      [] {
        MechanismRegistry registry;
        RegisterBuiltinMechanisms(registry);
        CreateMechanism(registry,
                        ModelFile::Parse(R"({"mechanism": "9-XYZ", "nominal": {}})", "m.json"));
      }(),
      UsageError);
  std::string two_limbs = std::string(kNominal);
  two_limbs.insert(two_limbs.rfind('}'), R"(, "identified": {"limbs": [{}, {}]})");
  CHECK(ErrorOf(two_limbs).find("identified.limbs: the 3-PRS has 3 limbs, found 2") !=
        std::string::npos);
  std::string bad_normal = std::string(kNominal);
  const std::string limb =
      R"({"n": [0, 1, 0], "d": 0, "s": [0.2, 0, 0], "Q": [0.314, 0, 0.3], "qhat": [0, 0, 1], "l": 0.514})";
  bad_normal.insert(
      bad_normal.rfind('}'),
      ", \"identified\": {\"limbs\": [" + limb + ", " + limb +
          R"(, {"n": [0, 2, 0], "d": 0, "s": [0.2, 0, 0], "Q": [0.314, 0, 0.3], "qhat": [0, 0, 1], "l": 0.514}]})");
  CHECK(ErrorOf(bad_normal).find("identified.limbs[3].n: must be a unit vector, has norm 2") !=
        std::string::npos);
}
