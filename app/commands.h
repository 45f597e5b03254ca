#pragma once
// The subcommands of `pkmcal`, each a function of its parsed options. main.cpp parses the
// command line (CLI11); these run the command. Each returns the exit status, and throws
// pkmcal::Error (exit 1) or pkmcal::UsageError (exit 2) with a one-line message.

#include <string>
#include <vector>

#include "pkmcal/framework/mechanism_registry.h"

namespace pkmcal::app {

struct ValidateOptions {
  std::string model, data;
  bool json = false;
  bool rows = false;  // with json: the per-row errors
};
int RunValidate(const MechanismRegistry& registry, const ValidateOptions& options);

struct ForwardOptions {
  std::string model, inputs;  // inputs: "q1,...,qN"
  bool json = false;
};
int RunForward(const MechanismRegistry& registry, const ForwardOptions& options);

struct InverseOptions {
  // exactly one of pose ("x,y,z,qw,qx,qy,qz"), abz and independent (the mechanism's
  // independent coordinates, in the order of Mechanism::IndependentCoordinates)
  std::string model, pose, abz, independent;
  bool json = false;
};
int RunInverse(const MechanismRegistry& registry, const InverseOptions& options);

struct PredictOptions {
  std::string model, report, data;
  bool json = false;
  bool rows = false;  // with json: the per-row sigmas
};
int RunPredict(const MechanismRegistry& registry, const PredictOptions& options);

struct PlanPosesOptions {
  std::string model, out, candidates;  // candidates: an inputs file instead of the range
  int count = 0;
  double range = -1.0;  // < 0: the mechanism's default
  int levels = 0;       // candidate grid levels per input; 0: the default
  double sigma = 1e-5;  // noise per reflector coordinate (m) of the prediction
  unsigned long long seed = 1;
  bool seed_only = false, json = false;
};
int RunPlanPoses(const MechanismRegistry& registry, const PlanPosesOptions& options);

}  // namespace pkmcal::app

namespace pkmcal::app {

struct SimulateOptions {
  std::string model, out, split_out, truth_out, form = "pose";
  std::string inputs;  // an inputs file to simulate at instead of the grid
  int grid = 6;
  double range = -1.0;  // < 0: the mechanism's default
  double noise = 0.0, perturb = 0.0;
  double perturb_gains = 0.0;  // sigma of the relative gain errors (docs/gains.md)
  unsigned long long seed = 1;
};
int RunSimulate(const MechanismRegistry& registry, const SimulateOptions& options);

struct InitOptions {
  std::string mechanism, out;
};
int RunInit(const MechanismRegistry& registry, const InitOptions& options);

}  // namespace pkmcal::app

namespace pkmcal {
class OptimizerRegistry;
}

namespace pkmcal::app {

struct CalibrateOptions {
  std::string model, data, out, report, optimizer = "gauss-newton";
  bool refine = false;            // accepted, changes nothing: the whole plan runs by default
  bool seed_only = false;         // the seed's staged steps alone (CalibrationOptions::refine off)
  std::string validate;           // a held-out measurement file to validate the model on
  int cross_validate = 0;         // K-fold cross-validation (0: none)
  bool gains = false;             // identify the actuator gains (docs/gains.md)
  bool keep_unconverged = false;  // write the model of a calibration that is not sound
  int threads = 1;
  bool robust = false;           // --robust (docs/robust.md)
  std::string loss, loss_scale;  // --loss NAME --loss-scale S; empty: not given
  // --fix NAME, --prior NAME=SIGMA (repeatable); --sigma, --sigma-rad, --sd-tolerance as typed
  // (empty: not given), checked by RunCalibrate (docs/fit-verdict.md).
  std::vector<std::string> fix, prior;
  std::string sigma, sigma_rad, sd_tolerance;
};
/// The bound of `calibrate --threads` (a usage error above it): more threads than sub-problems
/// gain nothing, and each costs a stack.
inline constexpr int kMaxThreads = 256;
int RunCalibrate(const MechanismRegistry& mechanisms, const OptimizerRegistry& optimizers,
                 const CalibrateOptions& options);

}  // namespace pkmcal::app

namespace pkmcal::app {

struct BenchOptions {
  std::string model, data, validate;
  std::vector<std::string> methods, optimizers;  // empty: the defaults
  int repeat = 5;
  bool json = false;
};
int RunBench(const MechanismRegistry& mechanisms, const OptimizerRegistry& optimizers,
             const BenchOptions& options);

}  // namespace pkmcal::app

namespace pkmcal::app {

struct ImportOptions {
  std::string data, map, out;
};
int RunImport(const ImportOptions& options);

}  // namespace pkmcal::app

namespace pkmcal::app {

struct ReportOptions {
  std::string report, model, html, before, after;  // before and after: both or neither
};
int RunReport(const MechanismRegistry& registry, const ReportOptions& options);

}  // namespace pkmcal::app

namespace pkmcal::app {

struct CheckPluginOptions {
  std::string mechanism, model;  // model: empty for the type's default design
  bool json = false;
};
/// The conformance kit (pkmcal/framework/conformance.h): exit 0 when every check passes;
/// Error (exit 1) naming the failing checks otherwise.
int RunCheckPlugin(const MechanismRegistry& registry, const CheckPluginOptions& options);

}  // namespace pkmcal::app

namespace pkmcal::app {

struct MonteCarloOptions {
  std::string model, truth, inputs, check;  // check: empty for the inputs' own rows
  std::string form = "points";
  int draws = 0;
  double noise = 0.0;
  unsigned long long seed = 0;
  bool seed_only = false, json = false;
  bool per_draw = false;  // with json: every draw's numbers
};
/// `monte-carlo` (docs/uncertainty.md): a plan's accuracy and predicted uncertainty against a
/// known truth, over seeded noise draws.
int RunMonteCarlo(const MechanismRegistry& registry, const OptimizerRegistry& optimizers,
                  const MonteCarloOptions& options);

}  // namespace pkmcal::app
