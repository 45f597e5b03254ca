#include <fmt/format.h>

#include <cstdio>

#include "command_support.h"
#include "commands.h"
#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/inputs_csv.h"
#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/simulation.h"
#include "simulated_files.h"

namespace pkmcal::app {
namespace {

// Height of the platform reflectors above the spherical joints' plane (the seed's Section 4
// identifies ~0.024 m).
constexpr double kReflectorHeight = 0.024;

}  // namespace

SimulatedFiles SimulateFiles(const LoadedModel& model, const SimulateOptions& options, double range,
                             const std::vector<InputRow>& input_rows) {
  const int actuators = model.mechanism->num_actuators();
  ExperimentOptions experiment_options;
  experiment_options.levels = options.grid;
  experiment_options.range = range;
  experiment_options.noise_sigma = options.noise;
  experiment_options.perturb = options.perturb;
  experiment_options.reflector_height = kReflectorHeight;
  experiment_options.perturb_gains = options.perturb_gains;
  experiment_options.seed = options.seed;
  for (const InputRow& row : input_rows) experiment_options.inputs.push_back(row.inputs);
  SimulatedExperiment experiment = SimulateExperiment(*model.mechanism, experiment_options);
  if (!input_rows.empty()) {  // the inputs file's ids, not the simulator's
    for (size_t row = 0; row < experiment.all.data.rows.size(); ++row) {
      const auto k = static_cast<size_t>(experiment.all.configuration[row]);
      experiment.all.data.rows[row].id = experiment.identify.rows[row].id = input_rows[k].id;
    }
  }
  const MeasurementForm form =
      options.form == "points" ? MeasurementForm::kPoints : MeasurementForm::kPose;

  const std::string gains_text =
      options.perturb_gains > 0.0 ? fmt::format("perturb gains {}, ", options.perturb_gains) : "";
  std::vector<std::string> comments = {
      input_rows.empty()
          ? fmt::format(
                "pkmcal simulate: {} from {}, grid {} levels x {} actuators over +-{} m, noise "
                "{} m, perturb {} m, {}seed {}",
                model.mechanism->name(), Printable(options.model, options.model.size()),
                options.grid, actuators, range, options.noise, options.perturb, gains_text,
                options.seed)
          : fmt::format(
                "pkmcal simulate: {} from {}, at the {} rows of {}, noise {} m, perturb {} m, "
                "{}seed {}",
                model.mechanism->name(), Printable(options.model, options.model.size()),
                input_rows.size(), Printable(options.inputs, options.inputs.size()), options.noise,
                options.perturb, gains_text, options.seed)};
  if (experiment.skipped > 0) {
    comments.push_back(fmt::format("skipped {} unreachable configurations", experiment.skipped));
  }
  MeasurementSet identify = options.split_out.empty() ? experiment.all.data : experiment.identify;
  MeasurementSet& holdout = experiment.validate;
  identify.form = holdout.form = form;
  SimulatedFiles files;
  files.skipped = experiment.skipped;
  files.rows = static_cast<int>(identify.rows.size());
  if (identify.rows.empty()) return files;

  if (!options.truth_out.empty()) {
    // The true machine in the data's frames: those of the reflector triangles.
    ModelWriter identified;
    experiment.truth->WriteIdentified(identified);
    files.truth = model.file.WithIdentified(std::move(identified)).Format();
  }
  auto with = [&](std::vector<std::string> c, const char* which) {
    if (!options.split_out.empty()) c.push_back(fmt::format("checkerboard split: {} rows", which));
    return c;
  };
  files.out = FormatMeasurementCsv(identify, with(comments, "identify"));
  if (!options.split_out.empty()) {
    files.split_out = FormatMeasurementCsv(holdout, with(comments, "validate"));
  }
  return files;
}

int RunSimulate(const MechanismRegistry& registry, const SimulateOptions& options) {
  if (options.form != "pose" && options.form != "points") {
    throw UsageError(fmt::format("--form: '{}' is neither 'pose' nor 'points'", options.form));
  }
  if (options.grid < 1) throw UsageError(fmt::format("--grid: {} is not positive", options.grid));
  if (!(options.noise >= 0.0)) throw UsageError("--noise: must be >= 0 (metres)");
  if (!(options.perturb >= 0.0)) throw UsageError("--perturb: must be >= 0 (metres)");
  if (!(options.perturb_gains >= 0.0 && options.perturb_gains < 0.5)) {
    throw UsageError("--perturb-gains: must be in [0, 0.5) (a relative gain error)");
  }
  // Outputs that cannot be written, or clash with each other or an input, fail before any work.
  const std::vector<std::string> inputs = CommandInputs(registry, {options.model, options.inputs});
  CheckOutputs({options.out, options.split_out, options.truth_out}, inputs);
  const LoadedModel model = LoadModel(registry, options.model);
  const MechanismType& type = registry.Find(model.mechanism->name());
  const double range = options.range >= 0.0 ? options.range : type.default_input_range;
  const int actuators = model.mechanism->num_actuators();
  // --inputs: the configurations of an inputs file instead of the grid.
  std::vector<InputRow> input_rows;
  if (!options.inputs.empty()) input_rows = ReadInputsCsv(options.inputs, actuators);
  const double configurations = input_rows.empty() ? std::pow(options.grid, actuators)
                                                   : static_cast<double>(input_rows.size());
  if (input_rows.empty() && configurations > 2e6) {
    throw UsageError(
        fmt::format("--grid {}: {} configurations is more than 2e6", options.grid, configurations));
  }

  const SimulatedFiles files = SimulateFiles(model, options, range, input_rows);
  if (files.skipped > 0) {
    std::fprintf(stderr, "pkmcal simulate: skipped %d unreachable configurations of %.0f\n",
                 files.skipped, configurations);
  }
  if (files.rows == 0) throw Error("simulate: no reachable configuration to write");
  std::vector<OutputFile> outputs = {{options.out, files.out}};
  if (!options.split_out.empty()) outputs.push_back({options.split_out, files.split_out});
  if (!files.truth.empty()) outputs.push_back({options.truth_out, files.truth});
  WriteOutputs(outputs, inputs);
  return 0;
}

int RunInit(const MechanismRegistry& registry, const InitOptions& options) {
  const MechanismType& type = registry.Find(options.mechanism);
  ModelWriter nominal;
  if (type.write_default_nominal) type.write_default_nominal(nominal);
  const ModelFile model = ModelFile::Create(type.name, std::move(nominal), options.out);
  // The defaults must describe a machine the mechanism accepts.
  CreateMechanism(registry, model);
  WriteFileAtomically(options.out, model.Format(), CommandInputs(registry, {}));
  return 0;
}

}  // namespace pkmcal::app
