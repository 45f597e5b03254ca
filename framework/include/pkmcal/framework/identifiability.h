#pragma once
// What a mechanism's staged plan can identify at all, apart from any one data set.
//
// A degenerate sub-problem (DegenerateDataError) has one of two causes:
//   - structural: parameters that never appear apart in the plan's equations (a point and a
//     path that move together, two offsets that only ever add). The sub-problem is rank
//     deficient at the nominal geometry even on exact data from a full grid of inputs; no
//     measurement can fix it, only a plan that keeps them fixed (or identifies their
//     combination);
//   - the data's: the same sub-problem is full rank on that full grid, so more distinct
//     configurations, with every input varied, determine it.
// StructuralDeficiency tells them apart by running the plan on such exact data.

#include <optional>
#include <string>
#include <vector>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/mechanism.h"

namespace pkmcal {

/// Grid levels per actuator for an identifiability probe: at least 3, at most 6, and at most
/// about 1000 configurations in all (6 levels for 3 actuators, 3 for 6).
int IdentifiabilityGridLevels(int num_actuators);

/// Runs `machine`'s plan (with `options` and the fixed blocks and priors of
/// `run_options.choices`) on exact, noise-free poses of `machine` itself on a full grid of
/// inputs over [-range, range]. Returns the plan's DegenerateDataError message when a
/// sub-problem is rank deficient there (structural: no data set determines it), nothing when
/// every sub-problem is determined. Throws Error when too few grid points assemble.
std::optional<std::string> StructuralDeficiency(const Mechanism& machine,
                                                const CalibrationOptions& options,
                                                const PlanRunOptions& run_options, double range);

/// The message of a DegenerateDataError from calibrating `start` on some data, extended by
/// its cause: "... (structural: ...)" when StructuralDeficiency finds one, "... (the data's:
/// ...)" otherwise. Never throws: a probe that cannot run leaves the message as it was.
std::string ClassifyDegeneracy(const std::string& message, const Mechanism& start,
                               const CalibrationOptions& options, const PlanRunOptions& run_options,
                               double range);

/// The blocks of a plan's starting values that no stage produces: the plan keeps them at
/// their start (e.g. the deltas' platform joints e, which the data cannot tell apart from
/// the base-side points), in the plan's order.
std::vector<std::string> BlocksNotIdentified(const CalibrationPlan& plan);

}  // namespace pkmcal
