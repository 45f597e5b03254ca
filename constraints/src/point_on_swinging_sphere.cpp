// The math is in the header.
#include "pkmcal/constraints/point_on_swinging_sphere.h"

#include <fmt/format.h>

#include <Eigen/Core>
#include <cmath>

#include "jacobian_rows.h"
#include "pkmcal/framework/error.h"

namespace pkmcal {
namespace {

using Vec3 = Eigen::Map<const Eigen::Vector3d>;

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

PointOnSwingingSphere::PointOnSwingingSphere(PoseSeries platform_poses, std::vector<double> inputs,
                                             bool with_gain)
    : ActuatedConstraint(std::move(inputs), with_gain), poses_(std::move(platform_poses)) {
  if (poses_.size() != this->inputs().size()) {
    throw Error(
        fmt::format("{}: {} measurements but {} inputs; one input per measurement is "
                    "needed",
                    Name(), poses_.size(), this->inputs().size()));
  }
}

void PointOnSwingingSphere::EvaluateScaled(const double* const* blocks, double gain,
                                           double* residuals, double* const* jacobians,
                                           double* d_scaled_input) const {
  const Vec3 s(blocks[0]), A(blocks[1]), n(blocks[2]), c(blocks[3]);
  const double l = blocks[4][0];
  const Eigen::Vector3d n_cross_c = n.cross(c);
  const double n_dot_c = n.dot(c);
  for (size_t k = 0; k < poses_.size(); ++k) {
    const Pose& pose = poses_[k];
    const double q = gain * inputs()[k];
    const double cq = std::cos(q), sq = std::sin(q);
    const Eigen::Vector3d tip_offset = cq * c + sq * n_cross_c + (1.0 - cq) * n_dot_c * n;
    const Eigen::Vector3d e = pose.rotation * s + pose.position - A - tip_offset;
    const double length = e.norm();
    residuals[k] = length - l;
    const Eigen::RowVector3d u = e.transpose() / length;
    if (d_scaled_input) {
      d_scaled_input[k] = -u.dot(-sq * c + cq * n_cross_c + sq * n_dot_c * n);
    }
    if (!jacobians) continue;
    if (jacobians[0]) Put(jacobians[0] + 3 * k, u * pose.rotation);
    if (jacobians[1]) Put(jacobians[1] + 3 * k, -u);
    if (jacobians[2]) {
      const Eigen::Matrix3d d_n =
          sq * (-Skew(c)) +
          (1.0 - cq) * (n * c.transpose() + n_dot_c * Eigen::Matrix3d::Identity());
      Put(jacobians[2] + 3 * k, -u * d_n);
    }
    if (jacobians[3]) {
      const Eigen::Matrix3d M =
          cq * Eigen::Matrix3d::Identity() + sq * Skew(n) + (1.0 - cq) * n * n.transpose();
      Put(jacobians[3] + 3 * k, -u * M);
    }
    if (jacobians[4]) jacobians[4][k] = -1.0;
  }
}

void CrankPerpendicular::Evaluate(const double* const* blocks, double* residuals,
                                  double* const* jacobians) const {
  const Vec3 c(blocks[0]), n(blocks[1]);
  residuals[0] = c.dot(n);
  if (!jacobians) return;
  if (jacobians[0]) Put(jacobians[0], n.transpose());
  if (jacobians[1]) Put(jacobians[1], c.transpose());
}

void ConstantOrientation::Evaluate(const double* const* blocks, double* residuals,
                                   double* const* jacobians) const {
  const Eigen::Map<const Eigen::Matrix3d> R0(blocks[0]);
  for (size_t k = 0; k < rotations_.size(); ++k) {
    Eigen::Map<Eigen::Matrix3d>(residuals + 9 * k) = R0 - rotations_[k];
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>>(jacobians[0] + 81 * k) =
          Eigen::Matrix<double, 9, 9>::Identity();
    }
  }
}

}  // namespace pkmcal
