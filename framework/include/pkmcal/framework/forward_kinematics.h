#pragma once
// Forward kinematics of any mechanism: Newton's method on its six closure equations.

#include <Eigen/Core>
#include <string>

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/pose.h"

namespace pkmcal {

struct ForwardKinematicsOptions {
  int max_iterations = 50;
  /// Newton stops when the largest step component falls to this (m or rad), or the largest
  /// closure residual to `exact_residual` (m): quadratic convergence then leaves the pose
  /// exact to round-off.
  double step_tolerance = 1e-13;
  double exact_residual = 1e-15;
  /// A stop counts as converged when the largest closure residual is at most this (m).
  double accepted_residual = 1e-10;
};

enum class ForwardKinematicsStatus {
  kConverged,
  kNotConverged,      ///< max_iterations reached without convergence (input unreachable?)
  kSingular,          ///< the closure Jacobian became singular
  kOtherAssemblyMode  ///< converged, but not in the mechanism's working assembly mode
};

struct ForwardKinematicsResult {
  ForwardKinematicsStatus status = ForwardKinematicsStatus::kNotConverged;
  Pose pose;
  int iterations = 0;          ///< Newton steps taken
  double residual_norm = 0.0;  ///< largest |closure residual| at `pose` (m)
  bool converged() const { return status == ForwardKinematicsStatus::kConverged; }
  std::string Describe() const;  ///< one phrase for messages
};

/// Solves c(q, T) = 0 for T from the mechanism's initial guess. Never throws on numerical
/// failure: the status says what happened.
ForwardKinematicsResult SolveForwardKinematics(const Mechanism& mechanism,
                                               const Eigen::VectorXd& inputs,
                                               const ForwardKinematicsOptions& options = {});

/// The same from a given starting pose (a warm start near the solution, e.g. the pose of the
/// same inputs on a slightly different machine).
ForwardKinematicsResult SolveForwardKinematicsFrom(const Mechanism& mechanism,
                                                   const Eigen::VectorXd& inputs, const Pose& start,
                                                   const ForwardKinematicsOptions& options = {});

/// d(pose delta)/d(q) at an assembled pose, 6 x N, by implicit differentiation of the
/// closure: J_T dT + J_q dq = 0. Nothing if J_T is singular there.
std::optional<Eigen::MatrixXd> ForwardKinematicsJacobian(const Mechanism& mechanism,
                                                         const Eigen::VectorXd& inputs,
                                                         const Pose& pose);

}  // namespace pkmcal
