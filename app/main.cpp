// pkmcal: the command line (contract: interface.md section 3).
//
// Exit status: 0 success; 2 usage error (unknown option or command, missing argument,
// unknown mechanism or optimizer name); 1 any other failure. Every failure prints one line
// on stderr. CLI11's own codes (100-115) and two-line messages are mapped here.

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <functional>
#include <iostream>

#include "commands.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/mechanisms/builtin_mechanisms.h"

namespace {

// One line: CLI11 messages may hold newlines.
std::string OneLine(std::string message) {
  for (char& c : message)
    if (c == '\n') c = ' ';
  while (!message.empty() && message.back() == ' ') message.pop_back();
  return message;
}

int Fail(int status, const std::string& message) {
  std::fprintf(stderr, "pkmcal: error: %s\n", OneLine(message).c_str());
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pkmcal;
  CLI::App app{"pkmcal: geometric kinematic calibration of parallel kinematic machines"};
  app.require_subcommand(1);
  std::function<int(const MechanismRegistry&)> run;

  app::ValidateOptions validate;
  CLI::App* validate_cmd = app.add_subcommand(
      "validate", "Forward kinematics at each row's inputs, compared with the measured pose");
  validate_cmd->add_option("--model", validate.model, "Model file (JSON)")->required();
  validate_cmd->add_option("--data", validate.data, "Measurement file (CSV)")->required();
  validate_cmd->add_flag("--json", validate.json, "One JSON object on stdout");
  validate_cmd->callback([&] { run = [&](const auto& r) { return app::RunValidate(r, validate); }; });

  app::ForwardOptions forward;
  CLI::App* fk_cmd = app.add_subcommand("fk", "Forward kinematics: the pose at given inputs");
  fk_cmd->add_option("--model", forward.model, "Model file (JSON)")->required();
  fk_cmd->add_option("--q", forward.inputs, "Actuator inputs q1,...,qN (m or rad)")->required();
  fk_cmd->add_flag("--json", forward.json, "JSON output");
  fk_cmd->callback([&] { run = [&](const auto& r) { return app::RunForward(r, forward); }; });

  app::InverseOptions inverse;
  CLI::App* ik_cmd = app.add_subcommand("ik", "Inverse kinematics: the inputs for a pose");
  ik_cmd->add_option("--model", inverse.model, "Model file (JSON)")->required();
  CLI::Option* pose_opt =
      ik_cmd->add_option("--pose", inverse.pose, "Pose x,y,z,qw,qx,qy,qz (m, unit quaternion)");
  CLI::Option* abz_opt = ik_cmd->add_option(
      "--abz", inverse.abz, "Independent coordinates alpha,beta,z (rad, rad, m)");
  pose_opt->excludes(abz_opt);
  ik_cmd->add_flag("--json", inverse.json, "JSON output");
  ik_cmd->callback([&] {
    if (inverse.pose.empty() && inverse.abz.empty()) {
      throw CLI::RequiredError("one of --pose and --abz");
    }
    run = [&](const auto& r) { return app::RunInverse(r, inverse); };
  });

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return Fail(2, e.what());
  }

  try {
    MechanismRegistry registry;
    RegisterBuiltinMechanisms(registry);
    return run(registry);
  } catch (const UsageError& e) {
    return Fail(2, e.what());
  } catch (const std::exception& e) {
    return Fail(1, e.what());
  }
}
