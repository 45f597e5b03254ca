#include "pkmcal/framework/calibration.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pkmcal/framework/forward_kinematics.h"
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
  if (!(run.pose_form_noise.platform_radius > 0.0)) {
    run.pose_form_noise.platform_radius = start.PlatformRadius();
  }
  if (run.covariance && !run.replan) {
    run.replan = [&start, &options](std::shared_ptr<const MeasurementSet> moved) {
      return start.MakeCalibrationPlan(std::move(moved), options);
    };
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
  // Row by row, keeping only the first failure and the first row missed by more than the
  // machine's size: the same verdict as from ValidateModel's report, without holding a
  // report of every row (at 10^6 rows, 200 MB at calibrate's peak).
  const double size = MachineSize(identified);
  int failures = 0;
  const Measurement* first_failure = nullptr;
  std::string first_failure_why;
  const Measurement* first_miss = nullptr;
  double miss = 0.0;
  const WarmStartTrust trust = MeasuredPoseTrust(identified);
  for (const Measurement& m : data.rows) {
    const ForwardKinematicsResult fk =
        SolveForwardKinematicsNear(identified, m.inputs, m.pose, trust);
    if (!fk.converged()) {
      if (failures++ == 0) {
        first_failure = &m;
        first_failure_why = fk.Describe();
      }
      continue;
    }
    if (size > 0.0 && !first_miss) {
      // ComputePoseError's position_m, without its angles (this check needs no more).
      const double error = (fk.pose.position - m.pose.position).norm();
      if (error > size) {
        first_miss = &m;
        miss = error;
      }
    }
  }
  if (first_failure) {
    return fmt::format(
        "the identified model fails forward kinematics on {} of the {} rows it was identified "
        "from (first: {}row '{}': {})",
        failures, data.rows.size(), FormatLocation(data.source, first_failure->line, 0),
        first_failure->id, first_failure_why);
  }
  if (first_miss) {
    return fmt::format(
        "the identified model misses {}row '{}', one of the rows it was identified from, by "
        "{:.3g} m, more than the machine's size ({:.3g} m)",
        FormatLocation(data.source, first_miss->line, 0), first_miss->id, miss, size);
  }
  return {};
}

}  // namespace pkmcal
