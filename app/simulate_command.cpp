#include <fmt/format.h>

#include <cstdio>

#include "command_support.h"
#include "commands.h"
#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/simulation.h"

namespace pkmcal::app {
namespace {

// Height of the platform reflectors above the spherical joints' plane (the seed's Section 4
// identifies ~0.024 m).
constexpr double kReflectorHeight = 0.024;

}  // namespace

int RunSimulate(const MechanismRegistry& registry, const SimulateOptions& options) {
  if (options.form != "pose" && options.form != "points") {
    throw UsageError(fmt::format("--form: '{}' is neither 'pose' nor 'points'", options.form));
  }
  if (options.grid < 1) throw UsageError(fmt::format("--grid: {} is not positive", options.grid));
  if (!(options.noise >= 0.0)) throw UsageError("--noise: must be >= 0 (metres)");
  if (!(options.perturb >= 0.0)) throw UsageError("--perturb: must be >= 0 (metres)");
  const LoadedModel model = LoadModel(registry, options.model);
  const MechanismType& type = registry.Find(model.mechanism->name());
  const double range = options.range >= 0.0 ? options.range : type.default_input_range;
  const int actuators = model.mechanism->num_actuators();
  const double configurations = std::pow(options.grid, actuators);
  if (configurations > 2e6) {
    throw UsageError(fmt::format("--grid {}: {} configurations is more than 2e6", options.grid,
                                 configurations));
  }

  RandomStream random(options.seed);
  // The machine measured, in its joint frames, and the reflectors on it.
  std::unique_ptr<Mechanism> perturbed;
  ReflectorLayout layout;
  if (options.perturb > 0.0) {
    perturbed = model.mechanism->Perturbed(options.perturb, random);
    layout = OffsetReflectorLayout(perturbed->PlatformRadius(), perturbed->BaseRadius(),
                                   kReflectorHeight, random);
  } else {
    layout = CoincidentReflectorLayout(model.mechanism->PlatformRadius(),
                                       model.mechanism->BaseRadius());
  }
  const Mechanism& machine = perturbed ? *perturbed : *model.mechanism;

  const std::vector<Eigen::VectorXd> grid = InputGrid(actuators, options.grid, range);
  SimulationResult result = SimulateMeasurements(machine, grid, layout, options.noise, random);
  result.data.form = options.form == "points" ? MeasurementForm::kPoints : MeasurementForm::kPose;

  std::vector<std::string> comments = {fmt::format(
      "pkmcal simulate: {} from {}, grid {} levels x {} actuators over +-{} m, noise {} m, "
      "perturb {} m, seed {}",
      machine.name(), options.model, options.grid, actuators, range, options.noise,
      options.perturb, options.seed)};
  if (result.skipped > 0) {
    comments.push_back(fmt::format("skipped {} unreachable configurations", result.skipped));
    std::fprintf(stderr, "pkmcal simulate: skipped %d unreachable configurations of %zu\n",
                 result.skipped, grid.size());
  }

  // The checkerboard split (seed-notes): grid cells whose level indices sum to an even
  // number go to --out, odd ones to --split-out; every level stays in both halves.
  MeasurementSet identify = result.data, holdout = result.data;
  if (!options.split_out.empty()) {
    identify.rows.clear();
    holdout.rows.clear();
    for (Measurement& m : result.data.rows) {
      const int index = std::stoi(m.id.substr(1)) - 1;
      int sum = 0;
      for (int a = actuators - 1, rest = index; a >= 0; --a, rest /= options.grid) {
        sum += rest % options.grid;
      }
      (sum % 2 == 0 ? identify : holdout).rows.push_back(m);
    }
  }
  if (identify.rows.empty()) throw Error("simulate: no reachable configuration to write");

  const std::vector<std::string> inputs = {options.model};
  std::string truth;
  if (!options.truth_out.empty()) {
    // The true machine in the data's frames: those of the reflector triangles.
    const std::unique_ptr<Mechanism> in_data_frames =
        machine.ReExpressed(BaseReflectorFrame(layout), PlatformReflectorFrame(layout));
    ModelWriter identified;
    in_data_frames->WriteIdentified(identified);
    truth = model.file.WithIdentified(std::move(identified)).Format();
  }
  auto with = [&](std::vector<std::string> c, const char* which) {
    if (!options.split_out.empty()) c.push_back(fmt::format("checkerboard split: {} rows", which));
    return c;
  };
  WriteFileAtomically(options.out, FormatMeasurementCsv(identify, with(comments, "identify")),
                      inputs);
  if (!options.split_out.empty()) {
    WriteFileAtomically(options.split_out,
                        FormatMeasurementCsv(holdout, with(comments, "validate")), inputs);
  }
  if (!truth.empty()) WriteFileAtomically(options.truth_out, truth, inputs);
  return 0;
}

int RunInit(const MechanismRegistry& registry, const InitOptions& options) {
  const MechanismType& type = registry.Find(options.mechanism);
  ModelWriter nominal;
  if (type.write_default_nominal) type.write_default_nominal(nominal);
  const ModelFile model = ModelFile::Create(type.name, std::move(nominal), options.out);
  // The defaults must describe a machine the mechanism accepts.
  CreateMechanism(registry, model);
  WriteFileAtomically(options.out, model.Format());
  return 0;
}

}  // namespace pkmcal::app
