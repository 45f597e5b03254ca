#include <fmt/format.h>

#include <cstdio>

#include "command_support.h"
#include "commands.h"
#include "measurement_input.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/pose_error.h"
#include "validation_output.h"

namespace pkmcal::app {

int RunValidate(const MechanismRegistry& registry, const ValidateOptions& options) {
  const LoadedModel model = LoadModel(registry, options.model);
  const MeasurementSet data =
      ReadMeasurementsShowingProgress(options.data, model.mechanism->num_actuators());
  const ValidationReport report = ValidateModel(*model.mechanism, data);

  if (options.json) {
    WriteValidationJson(report, options.rows, stdout);
  } else {
    fmt::print("model {} ({}) on {}: {} poses, {} forward-kinematics failures\n", options.model,
               model.mechanism->name(), options.data, report.poses, report.fk_failures);
    PrintValidationTable(report);
    PrintFkFailures(report, options.data);
  }
  if (!report.position) {
    throw Error(fmt::format("{}: forward kinematics converged for none of the {} rows",
                            options.data, report.poses));
  }
  return 0;
}

}  // namespace pkmcal::app
