// pkmcal: the command line (contract: interface.md section 3).
//
// Exit status: 0 success; 2 usage error (unknown option or command, missing argument,
// unknown mechanism or optimizer name); 1 any other failure. Every failure prints one line
// on stderr. CLI11's own codes (100-115) and two-line messages are mapped here.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <functional>
#include <iostream>
#include <limits>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "command_support.h"
#include "commands.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/optimizer_registry.h"
#include "pkmcal/mechanisms/builtin_mechanisms.h"
#include "pkmcal/plugins/nlopt_optimizer.h"
#include "pkmcal/plugins/plugin_loader.h"
#include "plugins_command.h"

namespace {

// One line: CLI11 messages may hold newlines.
std::string OneLine(std::string message) {
  for (char& c : message)
    if (c == '\n') c = ' ';
  while (!message.empty() && message.back() == ' ') message.pop_back();
  return message;
}

int Fail(int status, const std::string& message) {
  // Escaped: messages name files and echo values, which may hold terminal escapes or bytes
  // that are not UTF-8.
  std::fprintf(stderr, "pkmcal: error: %s\n", pkmcal::Printable(OneLine(message)).c_str());
  return status;
}

}  // namespace

namespace {

// glibc hands a freed block above 128 KiB back to the kernel at once, and trims the top of the
// heap when it is free: every Jacobian a calibration allocates and frees (per evaluation of
// the joint methods, per sub-problem of the staged ones) is then faulted in again page by
// page. On a virtual machine that tripled the two-step's time at 5e4 poses and slowed the
// full-pose baseline by a third at 108. A calibration's peak memory is small and short-lived:
// keep freed memory in the process.
void KeepFreedMemory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest on 64-bit; beyond it, mmap as before
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pkmcal;
  KeepFreedMemory();
  CLI::App app{"pkmcal: geometric kinematic calibration of parallel kinematic machines"};
  app.require_subcommand(1);
  std::function<int(const MechanismRegistry&)> run;
  OptimizerRegistry optimizers;
  RegisterNativeOptimizers(optimizers);
  RegisterNloptOptimizers(optimizers);

  app::ValidateOptions validate;
  CLI::App* validate_cmd = app.add_subcommand(
      "validate", "Forward kinematics at each row's inputs, compared with the measured pose");
  validate_cmd->add_option("--model", validate.model, "Model file (JSON)")->required();
  validate_cmd->add_option("--data", validate.data, "Measurement file (CSV)")->required();
  validate_cmd->add_flag("--json", validate.json, "One JSON object on stdout");
  validate_cmd
      ->add_flag("--rows", validate.rows, "With --json: the errors of every row, in file order")
      ->needs("--json");
  validate_cmd->callback(
      [&] { run = [&](const auto& r) { return app::RunValidate(r, validate); }; });

  app::PredictOptions predict;
  CLI::App* predict_cmd = app.add_subcommand(
      "predict", "Predicted pose error of a calibrated model at given inputs (its covariance)");
  predict_cmd->add_option("--model", predict.model, "Calibrated model file (JSON)")->required();
  predict_cmd->add_option("--report", predict.report, "Its calibrate --report (JSON)")->required();
  predict_cmd->add_option("--data", predict.data, "Inputs or measurement file (CSV)")->required();
  predict_cmd->add_flag("--json", predict.json, "One JSON object on stdout");
  predict_cmd->add_flag("--rows", predict.rows, "With --json: the sigmas of every row")
      ->needs("--json");
  predict_cmd->callback([&] { run = [&](const auto& r) { return app::RunPredict(r, predict); }; });

  app::PlanPosesOptions plan;
  CLI::App* plan_cmd = app.add_subcommand(
      "plan-poses", "The N configurations to measure that determine the calibration best");
  plan_cmd->add_option("--model", plan.model, "Model file (JSON)")->required();
  plan_cmd->add_option("--count", plan.count, "Rows to choose")
      ->check(app::WholeNumberIn(0, 1000000))
      ->required();
  plan_cmd->add_option("--out", plan.out, "Inputs file to write (CSV: id, q1..qN)")->required();
  CLI::Option* plan_range =
      plan_cmd
          ->add_option("--range", plan.range,
                       "Candidates over [-A, A] per input (m or rad; default: the mechanism's)")
          ->check(app::NonNegativeNumber());
  CLI::Option* plan_levels =
      plan_cmd
          ->add_option("--levels", plan.levels,
                       "Candidate grid levels per input (default: at most 9, 1000 rows)")
          ->check(app::WholeNumberIn(2, 1000));
  plan_cmd
      ->add_option("--candidates", plan.candidates,
                   "Choose among the rows of this inputs file instead of a grid")
      ->excludes(plan_range)
      ->excludes(plan_levels);
  plan_cmd
      ->add_option("--sigma", plan.sigma,
                   "Noise per reflector coordinate (m) for the predicted accuracy")
      ->check(app::NonNegativeNumber())
      ->capture_default_str();
  plan_cmd->add_option("--seed", plan.seed, "Seed of the search and of the noise draw")
      ->check(app::WholeNumberIn(0, std::numeric_limits<unsigned long long>::max()))
      ->capture_default_str();
  plan_cmd->add_flag("--seed-only", plan.seed_only, "Plan for the staged steps alone");
  plan_cmd->add_flag("--json", plan.json, "One JSON object on stdout");
  plan_cmd->callback([&] { run = [&](const auto& r) { return app::RunPlanPoses(r, plan); }; });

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
  CLI::Option* abz_opt = ik_cmd->add_option("--abz", inverse.abz,
                                            "Independent coordinates alpha,beta,z (rad, rad, m)");
  CLI::Option* independent_opt = ik_cmd->add_option(
      "--independent", inverse.independent,
      "The mechanism's independent coordinates v1,v2,... in the order `plugins --json` lists");
  pose_opt->excludes(abz_opt);
  independent_opt->excludes(pose_opt)->excludes(abz_opt);
  ik_cmd->add_flag("--json", inverse.json, "JSON output");
  ik_cmd->callback([&] {
    if (inverse.pose.empty() && inverse.abz.empty() && inverse.independent.empty()) {
      throw CLI::RequiredError("one of --pose, --abz and --independent");
    }
    run = [&](const auto& r) { return app::RunInverse(r, inverse); };
  });

  app::SimulateOptions simulate;
  CLI::App* sim_cmd = app.add_subcommand(
      "simulate", "Simulated tracker measurements of a machine on a grid of inputs");
  sim_cmd->add_option("--model", simulate.model, "Model file (JSON)")->required();
  sim_cmd->add_option("--out", simulate.out, "Measurement file to write (CSV)")->required();
  sim_cmd->add_option("--grid", simulate.grid, "Levels per actuator (N^k configurations)")
      ->check(app::WholeNumberIn(1, 1000000))
      ->capture_default_str();
  sim_cmd
      ->add_option("--range", simulate.range,
                   "Half-range A of every input, over [-A, A] (m or rad; default: the "
                   "mechanism's)")
      ->check(app::NonNegativeNumber());
  sim_cmd
      ->add_option("--noise", simulate.noise,
                   "Standard deviation of the noise on each reflector coordinate (m)")
      ->check(app::NonNegativeNumber())
      ->capture_default_str();
  sim_cmd->add_option("--form", simulate.form, "pose or points")->capture_default_str();
  sim_cmd
      ->add_option("--perturb", simulate.perturb,
                   "Measure a machine with manufacturing errors of about this size (m), "
                   "reflector frames offset as on a real machine")
      ->check(app::NonNegativeNumber());
  sim_cmd
      ->add_option("--perturb-gains", simulate.perturb_gains,
                   "Measure a machine whose actuator gains are off by 1 + N(0, G^2) each")
      ->check(app::NonNegativeNumber());
  sim_cmd->add_option("--truth-out", simulate.truth_out,
                      "Write the true machine in the data's frames (model file)");
  sim_cmd->add_option("--split-out", simulate.split_out,
                      "Checkerboard split: odd grid cells here, even ones in --out");
  sim_cmd
      ->add_option("--inputs", simulate.inputs,
                   "Simulate at the rows of this inputs file (id, q1..qN), keeping their ids, "
                   "instead of a grid")
      ->excludes("--grid")
      ->excludes("--range")
      ->excludes("--split-out");
  sim_cmd->add_option("--seed", simulate.seed, "Seed of every random draw")
      ->check(app::WholeNumberIn(0, std::numeric_limits<unsigned long long>::max()))
      ->capture_default_str();
  sim_cmd->callback([&] { run = [&](const auto& r) { return app::RunSimulate(r, simulate); }; });

  app::CalibrateOptions calibrate;
  CLI::App* cal_cmd = app.add_subcommand(
      "calibrate", "Identify the machine's geometry from measurements (the whole plan)");
  cal_cmd->add_option("--model", calibrate.model, "Model file to start from (JSON)")->required();
  cal_cmd->add_option("--data", calibrate.data, "Measurement file (CSV)")->required();
  cal_cmd->add_option("--out", calibrate.out, "Identified model file to write (JSON)")->required();
  cal_cmd
      ->add_option("--optimizer", calibrate.optimizer,
                   "gauss-newton, levenberg-marquardt or nlopt:ALGORITHM")
      ->capture_default_str();
  cal_cmd->add_flag("--seed-only", calibrate.seed_only,
                    "Run the seed's staged steps alone, without the joint refinement stage");
  cal_cmd->add_flag("--refine", calibrate.refine,
                    "Accepted and changes nothing: the whole plan, refinement included, runs "
                    "by default");
  cal_cmd->add_option("--validate", calibrate.validate,
                      "Held-out measurements (CSV): their errors in the report and on stdout");
  cal_cmd
      ->add_option("--cross-validate", calibrate.cross_validate,
                   "K-fold cross-validation (row i in fold i mod K): the estimated held-out "
                   "errors in the report and on stdout")
      ->check(app::WholeNumberIn(2, 1000000000))
      ->type_name("K");
  cal_cmd->add_flag("--gains", calibrate.gains,
                    "Identify every actuator's gain (a scale on its input) with its limb");
  cal_cmd->add_option("--report", calibrate.report, "Write the calibration report (JSON)");
  cal_cmd
      ->add_option("--threads", calibrate.threads,
                   "Threads for the independent sub-problems of large stages (the result "
                   "is the same; at most " +
                       std::to_string(app::kMaxThreads) + ")")
      ->check(app::WholeNumberIn(1, app::kMaxThreads))
      ->capture_default_str();
  cal_cmd->add_flag("--keep-unconverged", calibrate.keep_unconverged,
                    "Write the model even when a sub-problem did not converge or the model "
                    "fails forward kinematics on identify rows (exit 0, a warning on stderr)");
  cal_cmd->add_flag("--robust", calibrate.robust,
                    "Data with blunders: find them, name them, leave them out (docs/robust.md)");
  cal_cmd->add_option("--loss", calibrate.loss,
                      "Robust loss on each row's residuals: huber, soft_l1, cauchy or tukey");
  cal_cmd->add_option("--loss-scale", calibrate.loss_scale, "The loss's scale (m; needs --loss)");
  cal_cmd->add_option("--fix", calibrate.fix,
                      "Keep these parameter blocks at their start (repeatable; * is a wildcard)");
  cal_cmd->add_option("--prior", calibrate.prior,
                      "NAME=SIGMA: a prior of SIGMA (m or rad) around the block's start "
                      "(repeatable)");
  cal_cmd->add_option("--sigma", calibrate.sigma,
                      "Tracker noise (m) per reflector coordinate (points form) or position "
                      "coordinate (pose form), for the fit verdict");
  cal_cmd->add_option("--sigma-rad", calibrate.sigma_rad,
                      "Orientation noise (rad) per axis of pose-form data, for the fit verdict");
  cal_cmd->add_option("--sd-tolerance", calibrate.sd_tolerance,
                      "Flag parameters whose standard deviation exceeds this (m or rad; "
                      "default 1e-3)");
  cal_cmd->callback(
      [&] { run = [&](const auto& r) { return app::RunCalibrate(r, optimizers, calibrate); }; });

  app::MonteCarloOptions monte_carlo;
  CLI::App* mc_cmd = app.add_subcommand(
      "monte-carlo",
      "A pose plan's calibration accuracy and predicted uncertainty, against a known truth");
  mc_cmd->add_option("--model", monte_carlo.model, "Nominal model to calibrate from (JSON)")
      ->required();
  mc_cmd->add_option("--truth", monte_carlo.truth, "The true machine (simulate --truth-out)")
      ->required();
  mc_cmd->add_option("--inputs", monte_carlo.inputs, "The plan: inputs file to measure (CSV)")
      ->required();
  mc_cmd->add_option("--check", monte_carlo.check,
                     "Inputs file where the errors are taken (default: --inputs' rows)");
  mc_cmd->add_option("--draws", monte_carlo.draws, "Noise draws")
      ->check(app::WholeNumberIn(2, 1000000))
      ->required();
  mc_cmd
      ->add_option("--noise", monte_carlo.noise,
                   "Standard deviation of the noise on each reflector coordinate (m; > 0)")
      ->check(app::NonNegativeNumber())
      ->required();
  mc_cmd->add_option("--form", monte_carlo.form, "points or pose")->capture_default_str();
  mc_cmd->add_option("--seed", monte_carlo.seed, "Seed of the draws' seeds")
      ->check(app::WholeNumberIn(0, std::numeric_limits<unsigned long long>::max()))
      ->capture_default_str();
  mc_cmd->add_flag("--seed-only", monte_carlo.seed_only, "Calibrate with the staged steps alone");
  mc_cmd->add_flag("--json", monte_carlo.json, "One JSON object on stdout");
  mc_cmd->add_flag("--per-draw", monte_carlo.per_draw, "With --json: every draw's numbers")
      ->needs("--json");
  mc_cmd->callback(
      [&] { run = [&](const auto& r) { return app::RunMonteCarlo(r, optimizers, monte_carlo); }; });

  app::BenchOptions bench;
  CLI::App* bench_cmd = app.add_subcommand(
      "bench", "Calibrate the same data with every method and optimizer, timed and validated");
  bench_cmd->add_option("--model", bench.model, "Model file to start from (JSON)")->required();
  bench_cmd->add_option("--data", bench.data, "Identification measurements (CSV)")->required();
  bench_cmd->add_option("--validate", bench.validate, "Held-out measurements (CSV)")->required();
  bench_cmd->add_option("--method", bench.methods,
                        "two-step, two-step+refine, simultaneous or full-pose (repeatable)");
  bench_cmd->add_option("--optimizer", bench.optimizers, "Optimizer name (repeatable)");
  bench_cmd->add_option("--repeat", bench.repeat, "Runs per case; the median time is reported")
      ->check(app::WholeNumberIn(1, 1000000))
      ->capture_default_str();
  bench_cmd->add_flag("--json", bench.json, "One JSON object per line per (method, optimizer)");
  bench_cmd->callback(
      [&] { run = [&](const auto& r) { return app::RunBench(r, optimizers, bench); }; });

  app::InitOptions init;
  CLI::App* init_cmd = app.add_subcommand(
      "init", "Write the nominal model file of a registered mechanism with its defaults");
  init_cmd->add_option("mechanism", init.mechanism, "Registered mechanism name")->required();
  init_cmd->add_option("--out", init.out, "Model file to write (JSON)")->required();
  init_cmd->callback([&] { run = [&](const auto& r) { return app::RunInit(r, init); }; });

  app::ImportOptions import;
  CLI::App* import_cmd = app.add_subcommand(
      "import",
      "Convert a tracker's, motion-capture system's or controller's file into the "
      "measurement CSV, as an import map describes");
  import_cmd->add_option("--data", import.data, "Foreign measurement file")->required();
  import_cmd->add_option("--map", import.map, "Import map (JSON, docs/import-map.md)")->required();
  import_cmd->add_option("--out", import.out, "Measurement file to write (CSV)")->required();
  import_cmd->callback([&] { run = [&](const auto&) { return app::RunImport(import); }; });

  app::ReportOptions report;
  CLI::App* report_cmd = app.add_subcommand(
      "report",
      "Write a self-contained HTML page of a calibration's tables and plots (docs/report.md)");
  report_cmd->add_option("--report", report.report, "calibrate --report output (JSON)")->required();
  report_cmd->add_option("--model", report.model, "The calibrated model file (JSON)")->required();
  report_cmd->add_option("--html", report.html, "HTML page to write")->required();
  report_cmd->add_option("--before", report.before,
                         "validate --json --rows output of the nominal model (with --after)");
  report_cmd->add_option("--after", report.after,
                         "validate --json --rows output of the calibrated model (with --before)");
  report_cmd->callback([&] { run = [&](const auto& r) { return app::RunReport(r, report); }; });

  app::CheckPluginOptions check_plugin;
  CLI::App* check_cmd = app.add_subcommand(
      "check-plugin",
      "Run the conformance kit on a mechanism: Jacobians, IK/FK, model files, identifiability");
  check_cmd->add_option("mechanism", check_plugin.mechanism, "Registered mechanism name")
      ->required();
  check_cmd->add_option("--model", check_plugin.model, "Check this model's machine (JSON)");
  check_cmd->add_flag("--json", check_plugin.json, "One JSON object on stdout");
  check_cmd->callback(
      [&] { run = [&](const auto& r) { return app::RunCheckPlugin(r, check_plugin); }; });

  // --- plugins: the `plugins` command and `--plugin PATH` ----------------------------------
  app::PluginsOptions plugins;
  CLI::App* plugins_cmd = app.add_subcommand(
      "plugins", "List the registered mechanisms (built-in and from plugins) and optimizers");
  plugins_cmd->add_flag("--json", plugins.json, "One JSON object on stdout");
  plugins_cmd->callback(
      [&] { run = [&](const auto& r) { return app::RunPlugins(r, optimizers, plugins); }; });

  // `--plugin PATH` (repeatable) before the command and on every subcommand: keep this after
  // the last add_subcommand. Each occurrence takes one path.
  std::vector<std::string> plugin_paths;
  std::deque<std::vector<std::string>> command_plugin_paths;
  const std::string plugin_help = "Load a mechanism plugin (shared library) first (repeatable)";
  app.add_option("--plugin", plugin_paths, plugin_help)->allow_extra_args(false)->type_name("PATH");
  for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    sub->add_option("--plugin", command_plugin_paths.emplace_back(), plugin_help)
        ->allow_extra_args(false)
        ->type_name("PATH");
  }
  // --- end plugins ------------------------------------------------------------------------

  // CLI11 reports an unknown command as "A subcommand is required": name it instead.
  std::string names;
  bool known = false;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
    known |= argc > 1 && sub->get_name() == argv[1];
  }
  if (argc > 1 && argv[1][0] != '-' && !known) {
    return Fail(2, fmt::format("unknown command '{}' (commands: {})", argv[1], names));
  }
  // Before the command only --plugin PATH and help are known: name anything else (CLI11
  // reports "A subcommand is required" for `pkmcal --bogus`).
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--plugin") {
      ++i;
      continue;
    }
    if (arg.rfind("--plugin=", 0) == 0) continue;
    if (arg == "-h" || arg == "--help" || arg == "--help-all" || arg.empty() || arg[0] != '-') {
      break;
    }
    return Fail(2,
                fmt::format("unknown option '{}' before the command (commands: {})", arg, names));
  }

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

  // Declared outside the try: plugin libraries stay loaded until every machine and every
  // exception made by their code is gone.
  MechanismRegistry registry;
  try {
    RegisterBuiltinMechanisms(registry);
    // --- plugins: PKMCAL_PLUGIN_PATH's folders at start, then each --plugin ----------------
    if (const char* folders = std::getenv(kPluginPathVariable)) {
      LoadMechanismPluginsFromSearchPath(registry, folders);
    }
    for (const std::vector<std::string>& paths : command_plugin_paths) {
      plugin_paths.insert(plugin_paths.end(), paths.begin(), paths.end());
    }
    for (const std::string& path : plugin_paths) LoadMechanismPlugin(registry, path);
    // --- end plugins ----------------------------------------------------------------------
    return run(registry);
  } catch (const UsageError& e) {
    return Fail(2, e.what());
  } catch (const std::exception& e) {
    return Fail(1, e.what());
  } catch (...) {
    // The plugin loader turns what a plugin's code throws into PluginError; this is the last
    // guard (a plugin's constraint, say), never std::terminate.
    std::string plugins;
    for (const MechanismType* type : registry.Types()) {
      if (type->library) plugins += (plugins.empty() ? "" : ", ") + type->source;
    }
    return Fail(1, plugins.empty()
                       ? std::string("an exception that is not a std::exception")
                       : "an exception that is not a std::exception, from a plugin's code "
                         "(loaded: " +
                             plugins + ")");
  }
}
