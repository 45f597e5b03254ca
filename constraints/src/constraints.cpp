// The geometric constraints' residuals and Jacobians; the math is in each header.
#include <Eigen/Core>
#include <cmath>

#include "pkmcal/constraints/planar_point_on_circle.h"
#include "pkmcal/constraints/point_on_line.h"
#include "pkmcal/constraints/point_on_plane.h"
#include "pkmcal/constraints/point_on_sphere.h"

namespace pkmcal {
namespace {
using Vec3 = Eigen::Map<const Eigen::Vector3d>;
void Put(double* out, const Eigen::RowVector3d& row) {
  Eigen::Map<Eigen::RowVector3d> target(out);
  target = row;
}
void PutMatrix(double* out, const Eigen::Matrix3d& matrix) {
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> target(out);
  target = matrix;
}
}  // namespace

void PointOnPlane::Evaluate(const double* const* blocks, double* residuals,
                            double* const* jacobians) const {
  const Vec3 n(blocks[0]), s(blocks[2]);
  const double d = blocks[1][0];
  const Eigen::Vector3d point = pose_.rotation * s + pose_.position;
  residuals[0] = n.dot(point) - d;
  if (!jacobians) return;
  if (jacobians[0]) Put(jacobians[0], point.transpose());
  if (jacobians[1]) jacobians[1][0] = -1.0;
  if (jacobians[2]) Put(jacobians[2], n.transpose() * pose_.rotation);
}

void PointOnSlidingSphere::Evaluate(const double* const* blocks, double* residuals,
                                    double* const* jacobians) const {
  const Vec3 s(blocks[0]), Q(blocks[1]), qhat(blocks[2]);
  const double l = blocks[3][0];
  const Eigen::Vector3d e = pose_.rotation * s + pose_.position - Q - input_ * qhat;
  const double length = e.norm();
  residuals[0] = length - l;
  if (!jacobians) return;
  const Eigen::RowVector3d direction = e.transpose() / length;
  if (jacobians[0]) Put(jacobians[0], direction * pose_.rotation);
  if (jacobians[1]) Put(jacobians[1], -direction);
  if (jacobians[2]) Put(jacobians[2], -input_ * direction);
  if (jacobians[3]) jacobians[3][0] = -1.0;
}

void PointOnGrowingSphere::Evaluate(const double* const* blocks, double* residuals,
                                    double* const* jacobians) const {
  const Vec3 s(blocks[0]), A(blocks[1]);
  const double L = blocks[2][0];
  const Eigen::Vector3d e = pose_.rotation * s + pose_.position - A;
  const double length = e.norm();
  residuals[0] = length - (L + input_);
  if (!jacobians) return;
  const Eigen::RowVector3d direction = e.transpose() / length;
  if (jacobians[0]) Put(jacobians[0], direction * pose_.rotation);
  if (jacobians[1]) Put(jacobians[1], -direction);
  if (jacobians[2]) jacobians[2][0] = -1.0;
}

void PlanarPointOnSlidingCircle::Evaluate(const double* const* blocks, double* residuals,
                                          double* const* jacobians) const {
  const Eigen::Map<const Eigen::Vector2d> r_Q(blocks[0]);
  const double phi = blocks[1][0], l = blocks[2][0];
  const Eigen::Vector2d direction(std::cos(phi), std::sin(phi));
  const Eigen::Vector2d e = r_Q + input_ * direction - point_;
  const double length = e.norm();
  residuals[0] = length - l;
  if (!jacobians) return;
  const Eigen::Vector2d unit = e / length;
  if (jacobians[0]) {
    jacobians[0][0] = unit.x();
    jacobians[0][1] = unit.y();
  }
  if (jacobians[1]) jacobians[1][0] = input_ * unit.dot(Eigen::Vector2d(-direction.y(), direction.x()));
  if (jacobians[2]) jacobians[2][0] = -1.0;
}

void PointOnLine::Evaluate(const double* const* blocks, double* residuals,
                           double* const* jacobians) const {
  const Vec3 s(blocks[0]), c(blocks[1]), u(blocks[2]);
  const Eigen::Vector3d w = pose_.rotation * s + pose_.position - c;
  const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - u * u.transpose();
  Eigen::Map<Eigen::Vector3d> offset(residuals);
  offset = projector * w;
  if (!jacobians) return;
  if (jacobians[0]) PutMatrix(jacobians[0], Eigen::Matrix3d(projector * pose_.rotation));
  if (jacobians[1]) PutMatrix(jacobians[1], Eigen::Matrix3d(-projector));
  if (jacobians[2]) {
    PutMatrix(jacobians[2], Eigen::Matrix3d(-u.dot(w) * Eigen::Matrix3d::Identity() - u * w.transpose()));
  }
}

}  // namespace pkmcal
