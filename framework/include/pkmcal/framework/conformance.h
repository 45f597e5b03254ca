#pragma once
// The conformance kit: the checks every mechanism type must pass, for a plugin author to run
// on their own mechanism (`pkmcal check-plugin NAME`, or CheckMechanism from a plugin's own
// tests). Each check measures its worst number and compares it with a tolerance:
//
//   closure-jacobian-pose        d(closure)/d(pose) and d(closure)/d(q) against central
//                                finite differences (h = 1e-6), off the assembled pose;
//   closure-jacobian-parameters  ClosureParameterJacobian along every block's tangent
//                                directions against finite differences of WithParameters;
//   ik-fk                        IK(FK(q)) = q on a grid over the default input range: every
//                                point must assemble and come back;
//   fk-ik                        FK(IK(T)) = T for poses made by CompletePose from independent
//                                coordinates near the grid's (not FK's own poses);
//   model-read-back              the identified model written, read back and built: the same
//                                forward kinematics (and Parameters -> WithParameters too);
//   re-expression                ReExpressed(base, tool)'s FK = base^-1 FK tool;
//   perturbation                 Perturbed changes the geometry (FK moves by about the scale),
//                                the same seed gives the same machine, and the perturbed
//                                machine round-trips through the model file;
//   identifiability              the staged plan on exact data of a full grid has no
//                                structurally undetermined parameter (identifiability.h),
//                                and on simulated noisy data of a perturbed machine every
//                                sub-problem converges, is full rank, and the held-out error
//                                is near the noise floor (the true machine's on those rows).
//
// Every check is run on the nominal machine and on one perturbed by ConformanceOptions::
// perturb (seeded); what a check throws is its failure, never the kit's.

#include <cstdint>
#include <string>
#include <vector>

#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/framework/model_file.h"

namespace pkmcal {

struct ConformanceOptions {
  /// The machine to check (its identified geometry if present, else its nominal); null: the
  /// type's default design (write_default_nominal).
  const ModelFile* model = nullptr;
  /// Half-range of every input (m or rad); <= 0: the type's default_input_range.
  double range = 0.0;
  int grid_levels = 3;    ///< levels per actuator of the kinematics checks' grid
  double perturb = 1e-3;  ///< the perturbed machine's manufacturing errors (m)
  double noise = 5e-6;    ///< the identifiability check's tracker noise (m per coordinate)
  std::uint64_t seed = 1;
  bool identifiability = true;  ///< run the identifiability check (the slowest)

  double jacobian_tolerance = 1e-6;  ///< |fd - analytic| / (1 + |analytic|), per column
  double ik_tolerance = 1e-9;        ///< |IK(FK(q)) - q|_inf (m or rad)
  double pose_tolerance = 1e-9;      ///< FK(IK(T)) vs T (m or rad)
  double same_kinematics = 1e-12;    ///< read-back, re-expression (m or rad)
  double floor_ratio = 1.5;          ///< held-out error / noise floor
};

struct ConformanceCheck {
  std::string name;  ///< "closure-jacobian-pose"
  bool passed = false;
  double worst = 0.0;      ///< the worst measured number (NaN when it could not be measured)
  double tolerance = 0.0;  ///< passes when worst <= tolerance (and nothing else failed)
  std::string unit;        ///< "m", "relative", "x floor"
  std::string detail;      ///< where the worst was, or what failed
  bool skipped = false;    ///< not applicable (e.g. a mechanism without Parameters()): passes
  /// "PASS closure-jacobian-pose  worst 1.2e-10 relative <= 1e-06 (...)".
  std::string Line() const;
};

struct ConformanceReport {
  std::string mechanism;
  std::string machine;  ///< what was checked ("default design", the model file)
  std::vector<ConformanceCheck> checks;
  bool passed() const;
  std::vector<std::string> failed() const;  ///< names of the failing checks
};

/// Runs every check on `type` (registered for the purpose in a registry of its own).
ConformanceReport CheckMechanism(const MechanismType& type, const ConformanceOptions& options = {});

}  // namespace pkmcal
