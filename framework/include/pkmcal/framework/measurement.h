#pragma once
// One measured configuration of a machine, and a set of them read from one file.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "pkmcal/framework/boxed_optional.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/reflector_frame.h"

namespace pkmcal {

/// The raw tracker coordinates of a points-form row: platform reflectors M1..M3, base N1..N3.
struct ReflectorPoints {
  ReflectorTriangle platform;
  ReflectorTriangle base;
};

struct Measurement {
  std::string id;          ///< the row's id column, or its 1-based data-row number
  Eigen::VectorXd inputs;  ///< actuator inputs q1..qN (metres or radians)
  Pose pose;               ///< measured {T} in {S} (built by Eqs. 22-23 in points form)
  /// The raw points, in points form (on the heap: a pose-form row holds one empty pointer).
  BoxedOptional<ReflectorPoints> points;
  int line = 0;  ///< the row's line in its file (1-based), 0 if not from a file
};

enum class MeasurementForm { kPose, kPoints };

struct MeasurementSet {
  std::string source;  ///< file the rows came from (for messages)
  MeasurementForm form = MeasurementForm::kPose;
  std::vector<Measurement> rows;
};

}  // namespace pkmcal
