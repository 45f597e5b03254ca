// The geometric constraints' residuals and Jacobians; the math is in each header. Each
// constraint holds a batch of measurements, one residual (three for a line) per measurement,
// Jacobians row-major with one row per residual.
#include <fmt/format.h>

#include <Eigen/Core>
#include <cmath>

#include "jacobian_rows.h"
#include "pkmcal/constraints/planar_point_on_circle.h"
#include "pkmcal/constraints/point_on_line.h"
#include "pkmcal/constraints/point_on_plane.h"
#include "pkmcal/constraints/point_on_sphere.h"
#include "pkmcal/framework/error.h"

namespace pkmcal {
namespace {

using Vec3 = Eigen::Map<const Eigen::Vector3d>;

void CheckSizes(const char* constraint, size_t measurements, size_t inputs) {
  if (measurements != inputs) {
    throw Error(
        fmt::format("{}: {} measurements but {} inputs; one input per measurement is "
                    "needed",
                    constraint, measurements, inputs));
  }
}

}  // namespace

PointOnSlidingSphere::PointOnSlidingSphere(PoseSeries platform_poses, std::vector<double> inputs,
                                           bool with_gain)
    : ActuatedConstraint(std::move(inputs), with_gain), poses_(std::move(platform_poses)) {
  CheckSizes(Name().c_str(), poses_.size(), this->inputs().size());
}

PointOnGrowingSphere::PointOnGrowingSphere(PoseSeries platform_poses, std::vector<double> inputs,
                                           bool with_gain)
    : ActuatedConstraint(std::move(inputs), with_gain), poses_(std::move(platform_poses)) {
  CheckSizes(Name().c_str(), poses_.size(), this->inputs().size());
}

PlanarPointOnSlidingCircle::PlanarPointOnSlidingCircle(std::vector<Eigen::Vector2d> points,
                                                       std::vector<double> inputs, bool with_gain)
    : ActuatedConstraint(std::move(inputs), with_gain), points_(std::move(points)) {
  CheckSizes(Name().c_str(), points_.size(), this->inputs().size());
}

PlanarPointOnGrowingCircle::PlanarPointOnGrowingCircle(std::vector<Eigen::Vector2d> points,
                                                       std::vector<double> inputs, bool with_gain)
    : ActuatedConstraint(std::move(inputs), with_gain), points_(std::move(points)) {
  CheckSizes(Name().c_str(), points_.size(), this->inputs().size());
}

void PointOnPlane::Evaluate(const double* const* blocks, double* residuals,
                            double* const* jacobians) const {
  EvaluateRows(0, NumRows(), blocks, residuals, jacobians);
}

void PointOnPlane::EvaluateRows(int begin, int end, const double* const* blocks, double* residuals,
                                double* const* jacobians) const {
  // The blocks' values and the Jacobians' pointers as locals: read through the pointers, every
  // store of a residual or Jacobian entry (a double that might alias them) made the compiler
  // load them again. The same arithmetic.
  const Eigen::Vector3d n = Vec3(blocks[0]), s = Vec3(blocks[2]);
  const double d = blocks[1][0];
  double* const dn = jacobians ? jacobians[0] : nullptr;
  double* const dd = jacobians ? jacobians[1] : nullptr;
  double* const ds = jacobians ? jacobians[2] : nullptr;
  for (int i = 0; i < end - begin; ++i) {
    const Pose& pose = poses_[static_cast<size_t>(begin + i)];
    const Eigen::Vector3d point = pose.rotation * s + pose.position;
    residuals[i] = n.dot(point) - d;
    if (dn) Put(dn + 3 * i, point.transpose());
    if (dd) dd[i] = -1.0;
    if (ds) Put(ds + 3 * i, n.transpose() * pose.rotation);
  }
}

void PointOnSlidingSphere::EvaluateScaled(const double* const* blocks, double gain,
                                          double* residuals, double* const* jacobians,
                                          double* d_scaled_input) const {
  ScaledRows(0, NumRows(), blocks, gain, residuals, jacobians, d_scaled_input);
}

void PointOnSlidingSphere::EvaluateRows(int begin, int end, const double* const* blocks,
                                        double* residuals, double* const* jacobians) const {
  ActuatedRows(*this, 4, begin, end, blocks, jacobians, [&](double gain, double* d_scaled_input) {
    ScaledRows(begin, end, blocks, gain, residuals, jacobians, d_scaled_input);
  });
}

void PointOnSlidingSphere::ScaledRows(int begin, int end, const double* const* blocks, double gain,
                                      double* residuals, double* const* jacobians,
                                      double* d_scaled_input) const {
  // Values and Jacobian pointers as locals (PointOnPlane::EvaluateRows says why).
  const Eigen::Vector3d s = Vec3(blocks[0]), Q = Vec3(blocks[1]), qhat = Vec3(blocks[2]);
  const double l = blocks[3][0];
  const double* const input = inputs().data();
  double* const ds = jacobians ? jacobians[0] : nullptr;
  double* const dQ = jacobians ? jacobians[1] : nullptr;
  double* const dqhat = jacobians ? jacobians[2] : nullptr;
  double* const dl = jacobians ? jacobians[3] : nullptr;
  for (int i = 0; i < end - begin; ++i) {
    const size_t k = static_cast<size_t>(begin + i);
    const Pose& pose = poses_[k];
    const double q = gain * input[k];
    const Eigen::Vector3d e = pose.rotation * s + pose.position - Q - q * qhat;
    const double length = e.norm();
    residuals[i] = length - l;
    if (d_scaled_input) d_scaled_input[i] = -qhat.dot(e) / length;
    if (!jacobians) continue;
    const Eigen::RowVector3d direction = e.transpose() / length;
    if (ds) Put(ds + 3 * i, direction * pose.rotation);
    if (dQ) Put(dQ + 3 * i, -direction);
    if (dqhat) Put(dqhat + 3 * i, -q * direction);
    if (dl) dl[i] = -1.0;
  }
}

void PointOnGrowingSphere::EvaluateScaled(const double* const* blocks, double gain,
                                          double* residuals, double* const* jacobians,
                                          double* d_scaled_input) const {
  ScaledRows(0, NumRows(), blocks, gain, residuals, jacobians, d_scaled_input);
}

void PointOnGrowingSphere::EvaluateRows(int begin, int end, const double* const* blocks,
                                        double* residuals, double* const* jacobians) const {
  ActuatedRows(*this, 3, begin, end, blocks, jacobians, [&](double gain, double* d_scaled_input) {
    ScaledRows(begin, end, blocks, gain, residuals, jacobians, d_scaled_input);
  });
}

void PointOnGrowingSphere::ScaledRows(int begin, int end, const double* const* blocks, double gain,
                                      double* residuals, double* const* jacobians,
                                      double* d_scaled_input) const {
  const Vec3 s(blocks[0]), A(blocks[1]);
  const double L = blocks[2][0];
  for (int i = 0; i < end - begin; ++i) {
    const size_t k = static_cast<size_t>(begin + i);
    const Pose& pose = poses_[k];
    const Eigen::Vector3d e = pose.rotation * s + pose.position - A;
    const double length = e.norm();
    residuals[i] = length - (L + gain * inputs()[k]);
    if (d_scaled_input) d_scaled_input[i] = -1.0;
    if (!jacobians) continue;
    const Eigen::RowVector3d direction = e.transpose() / length;
    if (jacobians[0]) Put(jacobians[0] + 3 * i, direction * pose.rotation);
    if (jacobians[1]) Put(jacobians[1] + 3 * i, -direction);
    if (jacobians[2]) jacobians[2][i] = -1.0;
  }
}

void PlanarPointOnSlidingCircle::EvaluateScaled(const double* const* blocks, double gain,
                                                double* residuals, double* const* jacobians,
                                                double* d_scaled_input) const {
  ScaledRows(0, NumRows(), blocks, gain, residuals, jacobians, d_scaled_input);
}

void PlanarPointOnSlidingCircle::EvaluateRows(int begin, int end, const double* const* blocks,
                                              double* residuals, double* const* jacobians) const {
  ActuatedRows(*this, 3, begin, end, blocks, jacobians, [&](double gain, double* d_scaled_input) {
    ScaledRows(begin, end, blocks, gain, residuals, jacobians, d_scaled_input);
  });
}

void PlanarPointOnSlidingCircle::ScaledRows(int begin, int end, const double* const* blocks,
                                            double gain, double* residuals,
                                            double* const* jacobians,
                                            double* d_scaled_input) const {
  // Values and Jacobian pointers as locals (PointOnPlane::EvaluateRows says why).
  const Eigen::Vector2d r_Q = Eigen::Map<const Eigen::Vector2d>(blocks[0]);
  const double phi = blocks[1][0], l = blocks[2][0];
  const Eigen::Vector2d direction(std::cos(phi), std::sin(phi));
  const Eigen::Vector2d normal(-direction.y(), direction.x());
  const double* const input = inputs().data();
  double* const dr = jacobians ? jacobians[0] : nullptr;
  double* const dphi = jacobians ? jacobians[1] : nullptr;
  double* const dl = jacobians ? jacobians[2] : nullptr;
  for (int i = 0; i < end - begin; ++i) {
    const size_t k = static_cast<size_t>(begin + i);
    const double q = gain * input[k];
    const Eigen::Vector2d e = r_Q + q * direction - points_[k];
    const double length = e.norm();
    residuals[i] = length - l;
    const Eigen::Vector2d unit = e / length;
    if (d_scaled_input) d_scaled_input[i] = unit.dot(direction);
    if (dr) {
      dr[2 * i] = unit.x();
      dr[2 * i + 1] = unit.y();
    }
    if (dphi) dphi[i] = q * unit.dot(normal);
    if (dl) dl[i] = -1.0;
  }
}

void PlanarPointOnGrowingCircle::EvaluateScaled(const double* const* blocks, double gain,
                                                double* residuals, double* const* jacobians,
                                                double* d_scaled_input) const {
  ScaledRows(0, NumRows(), blocks, gain, residuals, jacobians, d_scaled_input);
}

void PlanarPointOnGrowingCircle::EvaluateRows(int begin, int end, const double* const* blocks,
                                              double* residuals, double* const* jacobians) const {
  ActuatedRows(*this, 2, begin, end, blocks, jacobians, [&](double gain, double* d_scaled_input) {
    ScaledRows(begin, end, blocks, gain, residuals, jacobians, d_scaled_input);
  });
}

void PlanarPointOnGrowingCircle::ScaledRows(int begin, int end, const double* const* blocks,
                                            double gain, double* residuals,
                                            double* const* jacobians,
                                            double* d_scaled_input) const {
  const Eigen::Map<const Eigen::Vector2d> r_A(blocks[0]);
  const double L = blocks[1][0];
  for (int i = 0; i < end - begin; ++i) {
    const size_t k = static_cast<size_t>(begin + i);
    const Eigen::Vector2d e = points_[k] - r_A;
    const double length = e.norm();
    residuals[i] = length - (L + gain * inputs()[k]);
    if (d_scaled_input) d_scaled_input[i] = -1.0;
    if (!jacobians) continue;
    if (jacobians[0]) {
      jacobians[0][2 * i] = -e.x() / length;
      jacobians[0][2 * i + 1] = -e.y() / length;
    }
    if (jacobians[1]) jacobians[1][i] = -1.0;
  }
}

void PointOnLine::Evaluate(const double* const* blocks, double* residuals,
                           double* const* jacobians) const {
  EvaluateRows(0, NumRows(), blocks, residuals, jacobians);
}

void PointOnLine::EvaluateRows(int begin, int end, const double* const* blocks, double* residuals,
                               double* const* jacobians) const {
  const Vec3 s(blocks[0]), c(blocks[1]), u(blocks[2]);
  const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - u * u.transpose();
  for (int k = 0; k < end - begin; ++k) {
    const Pose& pose = poses_[static_cast<size_t>(begin + k)];
    const Eigen::Vector3d w = pose.rotation * s + pose.position - c;
    Eigen::Map<Eigen::Vector3d> offset(residuals + 3 * k);
    offset = projector * w;
    if (!jacobians) continue;
    if (jacobians[0]) PutMatrix(jacobians[0] + 9 * k, projector * pose.rotation);
    if (jacobians[1]) PutMatrix(jacobians[1] + 9 * k, -projector);
    if (jacobians[2]) {
      PutMatrix(jacobians[2] + 9 * k, -u.dot(w) * Eigen::Matrix3d::Identity() - u * w.transpose());
    }
  }
}

}  // namespace pkmcal
