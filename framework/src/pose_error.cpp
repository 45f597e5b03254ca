#include "pkmcal/framework/pose_error.h"

#include <cmath>

#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal {

namespace {

// WrapAngle(atan2(y1, x1) - atan2(y2, x2)), the difference of two angles as one angle:
// atan2(y1 x2 - x1 y2, x1 x2 + y1 y2), the angle of (x1 + i y1) / (x2 + i y2). One atan2
// instead of two, and no cancellation between two nearly equal angles (a difference of
// 4e-5 rad between two angles of 0.1 rad is exact to ~1e-18 rad this way, to ~3e-17 as a
// difference). It can give -pi where WrapAngle gives pi (the two are squared below). A
// zero vector (atan2(0, 0), where the signs of the zeros decide) takes the two angles.
double AngleDifference(double y1, double x1, double y2, double x2) {
  if ((x1 == 0.0 && y1 == 0.0) || (x2 == 0.0 && y2 == 0.0)) {
    return WrapAngle(std::atan2(y1, x1) - std::atan2(y2, x2));
  }
  return std::atan2(y1 * x2 - x1 * y2, x1 * x2 + y1 * y2);
}

}  // namespace

PoseError ComputePoseError(const Pose& computed, const Pose& measured) {
  PoseError error;
  error.position_m = (computed.position - measured.position).norm();
  error.orientation_rad = RotationAngleBetween(computed.rotation, measured.rotation);
  // The angles of EulerUVWFromRotation, differenced as above: alpha = atan2(-r12, r22),
  // beta = atan2(r02, hypot(r12, r22)), gamma = atan2(-r01, r00).
  const Eigen::Matrix3d& a = computed.rotation;
  const Eigen::Matrix3d& b = measured.rotation;
  const Eigen::Vector3d difference(
      AngleDifference(-a(1, 2), a(2, 2), -b(1, 2), b(2, 2)),
      AngleDifference(a(0, 2), std::hypot(a(1, 2), a(2, 2)), b(0, 2), std::hypot(b(1, 2), b(2, 2))),
      AngleDifference(-a(0, 1), a(0, 0), -b(0, 1), b(0, 0)));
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
