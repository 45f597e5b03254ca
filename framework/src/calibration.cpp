#include "pkmcal/framework/calibration.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pkmcal/framework/identifiability.h"
#include "pkmcal/framework/pose_error.h"

namespace pkmcal {
namespace {

// The machine's size (m): base and platform radii together, about its largest link; 0 when
// the mechanism does not say.
double MachineSize(const Mechanism& machine) {
  const double size = machine.BaseRadius() + machine.PlatformRadius();
  return std::isfinite(size) && size > 0.0 ? size : 0.0;
}

}  // namespace

Calibration Calibrate(const Mechanism& start, std::shared_ptr<const MeasurementSet> data,
                      const Optimizer& optimizer, const CalibrationOptions& options,
                      const PlanRunOptions& run_options) {
  PlanRunOptions run = run_options;
  if (!run.data) run.data = data;
  if (const double size = MachineSize(start); size > 0.0) {
    run.absurd_residual = std::min(run.absurd_residual, kAbsurdErrorInSizes * size);
  }
  const std::unique_ptr<CalibrationPlan> plan = start.MakeCalibrationPlan(std::move(data), options);
  Calibration calibration;
  // The actuator gains are kept unless options.gains asks for them (and then every gain is
  // identified): not listed.
  for (std::string& name : BlocksNotIdentified(*plan)) {
    const bool gain = name.size() > 5 && name.compare(name.size() - 5, 5, ".gain") == 0;
    if (!gain) calibration.not_identified.push_back(std::move(name));
  }
  calibration.result = RunPlan(*plan, optimizer, run);
  calibration.identified = start.WithParameters(*calibration.result.parameters);
  return calibration;
}

std::string IdentifiedModelFault(const Mechanism& identified, const MeasurementSet& data) {
  const ValidationReport report = ValidateModel(identified, data);
  if (report.fk_failures > 0) {
    for (const RowValidation& row : report.rows) {
      if (row.converged) continue;
      return fmt::format(
          "the identified model fails forward kinematics on {} of the {} rows it was identified "
          "from (first: {}row '{}': {})",
          report.fk_failures, report.poses, FormatLocation(data.source, row.line, 0), row.id,
          row.failure);
    }
  }
  const double size = MachineSize(identified);
  if (size <= 0.0) return {};
  for (const RowValidation& row : report.rows) {
    if (row.error.position_m > size) {
      return fmt::format(
          "the identified model misses {}row '{}', one of the rows it was identified from, by "
          "{:.3g} m, more than the machine's size ({:.3g} m)",
          FormatLocation(data.source, row.line, 0), row.id, row.error.position_m, size);
    }
  }
  return {};
}

}  // namespace pkmcal
