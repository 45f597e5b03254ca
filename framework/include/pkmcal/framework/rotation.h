#pragma once
// Rotation conventions of the seed paper and the contract.
//
// Euler angles (alpha, beta, gamma) follow the seed's Eq. (4): R = Rot(u, alpha) Rot(v, beta)
// Rot(w, gamma), rotations about the moving axes u, v, w (x-y-z intrinsic). Quaternions are
// Hamilton, scalar first (w, x, y, z), and rotate {T} coordinates into {S} coordinates.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pkmcal {

/// Angles (alpha, beta, gamma) in radians.
using EulerUVW = Eigen::Vector3d;

/// The seed's Eq. (4).
Eigen::Matrix3d RotationFromEulerUVW(double alpha, double beta, double gamma);
Eigen::Matrix3d RotationFromEulerUVW(const EulerUVW& angles);
/// The inverse of Eq. (4) with beta in [-pi/2, pi/2]; alpha, gamma in (-pi, pi].
EulerUVW EulerUVWFromRotation(const Eigen::Matrix3d& rotation);

/// Rotation of a unit quaternion given as (w, x, y, z); q is normalised first.
Eigen::Matrix3d RotationFromQuaternion(const Eigen::Vector4d& wxyz);
/// Unit quaternion (w, x, y, z) of a rotation, with w >= 0.
Eigen::Vector4d QuaternionFromRotation(const Eigen::Matrix3d& rotation);

/// The angle of the rotation a^T b in [0, pi], computed robustly as 2 atan2(|v|, |w|) of its
/// quaternion (w, v): accurate to round-off near 0, where acos of the trace loses ~1e-8 rad.
double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

/// Wraps an angle into (-pi, pi].
double WrapAngle(double angle);

/// The proper rotation closest to a 3x3 matrix in the Frobenius norm (polar decomposition).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& matrix);

}  // namespace pkmcal
