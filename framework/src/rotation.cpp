#include "pkmcal/framework/rotation.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

#include "pkmcal/framework/pose.h"

namespace pkmcal {

Eigen::Matrix3d ExpRotation(const Eigen::Vector3d& omega) {
  const double theta = omega.norm();
  if (theta < 1e-8) {
    // Second-order series: exact to round-off for |theta| < 1e-8.
    Eigen::Matrix3d omega_hat;
    omega_hat << 0, -omega.z(), omega.y(), omega.z(), 0, -omega.x(), -omega.y(), omega.x(), 0;
    return Eigen::Matrix3d::Identity() + omega_hat + 0.5 * omega_hat * omega_hat;
  }
  return Eigen::AngleAxisd(theta, omega / theta).toRotationMatrix();
}

Eigen::Vector3d LogRotation(const Eigen::Matrix3d& rotation) {
  const Eigen::Quaterniond q(rotation);
  const Eigen::Vector3d v = q.vec();
  const double sin_half = v.norm();
  if (sin_half < 1e-300) return Eigen::Vector3d::Zero();
  // Robust angle: 2 atan2(|v|, |w|), with the axis sign following w.
  const double angle = 2.0 * std::atan2(sin_half, std::abs(q.w()));
  return (q.w() < 0 ? -1.0 : 1.0) * angle / sin_half * v;
}

Pose RetractPose(const Pose& pose, const Vector6d& delta) {
  Pose result;
  result.position = pose.position + delta.head<3>();
  result.rotation = ExpRotation(delta.tail<3>()) * pose.rotation;
  return result;
}

Vector6d PoseDifference(const Pose& from, const Pose& to) {
  Vector6d delta;
  delta.head<3>() = to.position - from.position;
  delta.tail<3>() = LogRotation(to.rotation * from.rotation.transpose());
  return delta;
}

Eigen::Matrix3d RotationFromEulerUVW(double alpha, double beta, double gamma) {
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  const double cb = std::cos(beta), sb = std::sin(beta);
  const double cg = std::cos(gamma), sg = std::sin(gamma);
  Eigen::Matrix3d r;                                             // the seed's Eq. (4)
  r << cb * cg, -cb * sg, sb,                                    //
      ca * sg + sa * sb * cg, ca * cg - sa * sb * sg, -sa * cb,  //
      sa * sg - ca * sb * cg, sa * cg + ca * sb * sg, ca * cb;
  return r;
}

Eigen::Matrix3d RotationFromEulerUVW(const EulerUVW& angles) {
  return RotationFromEulerUVW(angles[0], angles[1], angles[2]);
}

EulerUVW EulerUVWFromRotation(const Eigen::Matrix3d& r) {
  // From Eq. (4): r02 = sin(beta), r12 = -sin(alpha) cos(beta), r22 = cos(alpha) cos(beta),
  // r01 = -cos(beta) sin(gamma), r00 = cos(beta) cos(gamma).
  const double alpha = std::atan2(-r(1, 2), r(2, 2));
  const double beta = std::atan2(r(0, 2), std::hypot(r(1, 2), r(2, 2)));
  const double gamma = std::atan2(-r(0, 1), r(0, 0));
  return {alpha, beta, gamma};
}

Eigen::Matrix3d RotationFromQuaternion(const Eigen::Vector4d& wxyz) {
  Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  q.normalize();
  return q.toRotationMatrix();
}

Eigen::Vector4d QuaternionFromRotation(const Eigen::Matrix3d& rotation) {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  Eigen::Vector4d wxyz(q.w(), q.x(), q.y(), q.z());
  if (wxyz[0] < 0) wxyz = -wxyz;
  return wxyz;
}

double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(a.transpose() * b));
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

double WrapAngle(double angle) {
  // Already in (-pi, pi]: remainder would return it unchanged (its quotient rounds to 0).
  if (angle > -M_PI && angle <= M_PI) return angle;
  double wrapped = std::remainder(angle, 2.0 * M_PI);  // in [-pi, pi]
  if (wrapped <= -M_PI) wrapped += 2.0 * M_PI;
  return wrapped;
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& matrix) {
  // With H = U S V^T (scaled to unit norm) and e = det(U) det(V), the nearest proper rotation
  // is U diag(1, 1, e) V^T. The cofactor matrix is e U diag(s2 s3, s1 s3, s1 s2) V^T: adding
  // it keeps U and V and moves the singular values to s_k + e s_i s_j, all positive when
  // e = 1, the last one negative when e = -1 (unless s2 and s3 nearly tie); either way the
  // sum has a positive determinant, and its orthogonal polar factor is the answer. So a
  // rank-2 H (a fit of three points) and a reflected one need no SVD: Higham's scaled Newton
  // iteration X <- (g X + X^-T / g) / 2 reaches the polar factor in a few closed-form 3 x 3
  // inverses. Its convergence is quadratic: once a step is below 1e-9 the iterate it
  // produced is exact to round-off.
  const double norm = matrix.norm();
  if (std::isfinite(norm) && norm > 0.0) {
    const Eigen::Matrix3d h = matrix / norm;
    Eigen::Matrix3d x;
    for (int j = 0; j < 3; ++j) x.col(j) = h.col((j + 1) % 3).cross(h.col((j + 2) % 3));
    x += h;
    if (x.determinant() > 1e-6) {
      for (int iteration = 0; iteration < 30; ++iteration) {
        const Eigen::Matrix3d inverse_t = x.inverse().transpose();
        const double g = std::sqrt(std::sqrt(inverse_t.squaredNorm() / x.squaredNorm()));
        const Eigen::Matrix3d next = 0.5 * (g * x + inverse_t / g);
        const double change = (next - x).norm();
        x = next;
        if (change <= 1e-9) return x;
      }
    }
  }
  // Nearly tied weakest singular values of a reflection, (nearly) rank 1, non-finite, or the
  // rare non-convergence: the SVD.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(matrix, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace pkmcal
