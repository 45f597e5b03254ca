#pragma once
// Pose errors between computed and measured poses, and their statistics: the seed's Eq. (25)
// and the contract's `validate --json` (interface.md section 3).

#include <optional>
#include <string>
#include <vector>

#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/pose.h"

namespace pkmcal {

struct PoseError {
  double position_m = 0.0;       ///< |p_computed - p_measured|, Eq. (25) first line
  double orientation_rad = 0.0;  ///< angle of R_computed^T R_measured (robust form)
  double euler_rad = 0.0;        ///< |wrapped (alpha, beta, gamma) differences|, Eq. (25)
};

PoseError ComputePoseError(const Pose& computed, const Pose& measured);

struct ErrorStatistics {
  double mean = 0.0, rms = 0.0, max = 0.0;
};
ErrorStatistics ComputeStatistics(const std::vector<double>& values);

struct RowValidation {
  std::string id;
  int line = 0;
  bool converged = false;
  std::string failure;  ///< forward kinematics' outcome when !converged
  Pose computed;
  PoseError error;
};

struct ValidationReport {
  int poses = 0;
  int fk_failures = 0;
  std::vector<RowValidation> rows;
  /// Over the converged rows; nothing when no row converged.
  std::optional<ErrorStatistics> position, orientation, euler;
};

/// Forward kinematics at each row's inputs, compared with the measured pose.
ValidationReport ValidateModel(const Mechanism& mechanism, const MeasurementSet& data);

}  // namespace pkmcal
