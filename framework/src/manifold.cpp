#include "pkmcal/framework/manifold.h"

#include <fmt/format.h>

#include <cmath>

#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal {

std::string EuclideanManifold::Name() const { return fmt::format("euclidean R{}", size_); }
Eigen::VectorXd EuclideanManifold::Plus(const Eigen::VectorXd& x,
                                        const Eigen::VectorXd& delta) const {
  return x + delta;
}
Eigen::VectorXd EuclideanManifold::Minus(const Eigen::VectorXd& y, const Eigen::VectorXd& x) const {
  return y - x;
}
Eigen::MatrixXd EuclideanManifold::PlusJacobian(const Eigen::VectorXd&) const {
  return Eigen::MatrixXd::Identity(size_, size_);
}

Eigen::VectorXd AngleManifold::Plus(const Eigen::VectorXd& x, const Eigen::VectorXd& delta) const {
  return Eigen::VectorXd::Constant(1, WrapAngle(x[0] + delta[0]));
}
Eigen::VectorXd AngleManifold::Minus(const Eigen::VectorXd& y, const Eigen::VectorXd& x) const {
  return Eigen::VectorXd::Constant(1, WrapAngle(y[0] - x[0]));
}
Eigen::MatrixXd AngleManifold::PlusJacobian(const Eigen::VectorXd&) const {
  return Eigen::MatrixXd::Identity(1, 1);
}

Eigen::Matrix<double, 3, 2> UnitVectorManifold::TangentBasis(const Eigen::Vector3d& x) {
  // Start from the coordinate axis least aligned with x: well conditioned for any x.
  int k = 0;
  x.cwiseAbs().minCoeff(&k);
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  a[k] = 1.0;
  const Eigen::Vector3d b1 = (a - a.dot(x) / x.squaredNorm() * x).normalized();
  const Eigen::Vector3d b2 = x.normalized().cross(b1);
  Eigen::Matrix<double, 3, 2> basis;
  basis << b1, b2;
  return basis;
}
Eigen::VectorXd UnitVectorManifold::Plus(const Eigen::VectorXd& x,
                                         const Eigen::VectorXd& delta) const {
  const Eigen::Vector3d moved = Eigen::Vector3d(x) + TangentBasis(x) * Eigen::Vector2d(delta);
  return moved.normalized();
}
Eigen::VectorXd UnitVectorManifold::Minus(const Eigen::VectorXd& y,
                                          const Eigen::VectorXd& x) const {
  // Plus(x, a) = y  <=>  x + B a = y / (x.y)  (for x.y > 0).
  return TangentBasis(x).transpose() * Eigen::Vector3d(y) / Eigen::Vector3d(x).dot(y);
}
Eigen::MatrixXd UnitVectorManifold::PlusJacobian(const Eigen::VectorXd& x) const {
  return TangentBasis(x);  // (I - x x^T) B = B for unit x
}

namespace {
Eigen::Matrix3d AsRotation(const Eigen::VectorXd& x) {
  return Eigen::Map<const Eigen::Matrix3d>(x.data());
}
Eigen::VectorXd AsVector(const Eigen::Matrix3d& r) {
  return Eigen::Map<const Eigen::VectorXd>(r.data(), 9);
}
Eigen::Matrix3d Hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d h;
  h << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return h;
}
}  // namespace

Eigen::VectorXd RotationManifold::Plus(const Eigen::VectorXd& x,
                                       const Eigen::VectorXd& delta) const {
  return AsVector(ExpRotation(Eigen::Vector3d(delta)) * AsRotation(x));
}
Eigen::VectorXd RotationManifold::Minus(const Eigen::VectorXd& y, const Eigen::VectorXd& x) const {
  return LogRotation(AsRotation(y) * AsRotation(x).transpose());
}
Eigen::MatrixXd RotationManifold::PlusJacobian(const Eigen::VectorXd& x) const {
  Eigen::MatrixXd J(9, 3);
  for (int k = 0; k < 3; ++k) {
    J.col(k) = AsVector(Hat(Eigen::Vector3d::Unit(k)) * AsRotation(x));
  }
  return J;
}

Eigen::VectorXd DirectionInPlaneManifold::Plus(const Eigen::VectorXd& x,
                                               const Eigen::VectorXd& delta) const {
  return Eigen::AngleAxisd(delta[0], axis_).toRotationMatrix() * Eigen::Vector3d(x);
}
Eigen::VectorXd DirectionInPlaneManifold::Minus(const Eigen::VectorXd& y,
                                                const Eigen::VectorXd& x) const {
  const Eigen::Vector3d a(x), b(y);
  return Eigen::VectorXd::Constant(1, std::atan2(a.cross(b).dot(axis_), a.dot(b)));
}
Eigen::MatrixXd DirectionInPlaneManifold::PlusJacobian(const Eigen::VectorXd& x) const {
  return axis_.cross(Eigen::Vector3d(x));
}

Eigen::VectorXd PointInPlaneManifold::Plus(const Eigen::VectorXd& x,
                                           const Eigen::VectorXd& delta) const {
  return x + basis_ * Eigen::Vector2d(delta);
}
Eigen::VectorXd PointInPlaneManifold::Minus(const Eigen::VectorXd& y,
                                            const Eigen::VectorXd& x) const {
  return basis_.transpose() * (y - x);
}
Eigen::MatrixXd PointInPlaneManifold::PlusJacobian(const Eigen::VectorXd&) const { return basis_; }

}  // namespace pkmcal
