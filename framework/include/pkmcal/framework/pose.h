#pragma once
// A rigid-body pose of the tool frame {T} in the base frame {S}, and its tangent space.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pkmcal {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Pose of {T} in {S}: x_S = rotation * x_T + position. Position in metres.
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();

  Eigen::Vector3d Apply(const Eigen::Vector3d& point_in_tool) const {
    return rotation * point_in_tool + position;
  }
  Pose Inverse() const {
    Pose inverse;
    inverse.rotation = rotation.transpose();
    inverse.position = -(inverse.rotation * position);
    return inverse;
  }
  /// (this * other): maps other's child frame into this pose's parent frame.
  Pose operator*(const Pose& other) const {
    Pose composed;
    composed.rotation = rotation * other.rotation;
    composed.position = rotation * other.position + position;
    return composed;
  }
};

/// The exponential map of so(3): the rotation by |omega| radians about omega.
Eigen::Matrix3d ExpRotation(const Eigen::Vector3d& omega);
/// The logarithm of SO(3): the rotation vector of R, |result| in [0, pi].
Eigen::Vector3d LogRotation(const Eigen::Matrix3d& rotation);

/// The pose perturbation used throughout pkmcal: delta = [dp; dtheta], both in {S}:
/// position + dp, ExpRotation(dtheta) * rotation. Jacobians "with respect to the pose" are
/// with respect to this delta.
Pose RetractPose(const Pose& pose, const Vector6d& delta);
/// The inverse of RetractPose: the delta with RetractPose(from, delta) == to.
Vector6d PoseDifference(const Pose& from, const Pose& to);

}  // namespace pkmcal
