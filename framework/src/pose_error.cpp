#include "pkmcal/framework/pose_error.h"

#include <cmath>

#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal {

PoseError ComputePoseError(const Pose& computed, const Pose& measured) {
  PoseError error;
  error.position_m = (computed.position - measured.position).norm();
  error.orientation_rad = RotationAngleBetween(computed.rotation, measured.rotation);
  const EulerUVW a = EulerUVWFromRotation(computed.rotation);
  const EulerUVW b = EulerUVWFromRotation(measured.rotation);
  Eigen::Vector3d difference;
  for (int k = 0; k < 3; ++k) difference[k] = WrapAngle(a[k] - b[k]);
  error.euler_rad = difference.norm();
  return error;
}

ErrorStatistics ComputeStatistics(const std::vector<double>& values) {
  ErrorStatistics s;
  if (values.empty()) return s;
  double sum = 0.0, sum_squares = 0.0;
  for (double v : values) {
    sum += v;
    sum_squares += v * v;
    s.max = std::max(s.max, v);
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sum_squares / n);
  return s;
}

ValidationReport ValidateModel(const Mechanism& mechanism, const MeasurementSet& data) {
  ValidationReport report;
  report.poses = static_cast<int>(data.rows.size());
  std::vector<double> position, orientation, euler;
  // Reserved: a vector that grows by doubling holds up to twice its rows at its peak.
  report.rows.reserve(data.rows.size());
  position.reserve(data.rows.size());
  orientation.reserve(data.rows.size());
  euler.reserve(data.rows.size());
  const WarmStartTrust trust = MeasuredPoseTrust(mechanism);
  for (const Measurement& m : data.rows) {
    RowValidation row;
    row.id = m.id;
    row.line = m.line;
    const ForwardKinematicsResult fk =
        SolveForwardKinematicsNear(mechanism, m.inputs, m.pose, trust);
    row.converged = fk.converged();
    row.computed = fk.pose;
    if (row.converged) {
      row.error = ComputePoseError(fk.pose, m.pose);
      position.push_back(row.error.position_m);
      orientation.push_back(row.error.orientation_rad);
      euler.push_back(row.error.euler_rad);
    } else {
      row.failure = fk.Describe();
      ++report.fk_failures;
    }
    report.rows.push_back(std::move(row));
  }
  if (!position.empty()) {
    report.position = ComputeStatistics(position);
    report.orientation = ComputeStatistics(orientation);
    report.euler = ComputeStatistics(euler);
  }
  return report;
}

}  // namespace pkmcal
