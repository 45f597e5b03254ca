#pragma once
// Forward kinematics of any mechanism: Newton's method on its six closure equations.

#include <Eigen/Core>
#include <limits>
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
  /// A first Newton step with a position component above `first_step_position` (m) or a
  /// rotation component above `first_step_rotation` (rad) stops at once (kNotConverged): a
  /// warm start that far from a solution is not worth finishing.
  double first_step_position = std::numeric_limits<double>::infinity();
  double first_step_rotation = std::numeric_limits<double>::infinity();
  /// Once a Newton step is at most this (m or rad), the following steps are chord steps:
  /// they reuse that step's factorization of the closure Jacobian (no Jacobian evaluated, no
  /// new LU) and converge linearly instead of quadratically. 0: every step is Newton's.
  /// SolveForwardKinematicsNear sets 1e-3 for its warm start (a start within ~1e-5 of the
  /// solution); a cold start keeps Newton's quadratic steps.
  double chord_radius = 0.0;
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
  bool warm = false;  ///< SolveForwardKinematicsNear: the hint's solve was taken (not the cold one)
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

/// How far the pose a warm start converges to may lie from its hint and still be taken.
struct WarmStartTrust {
  double position_m = 0.0;
  double rotation_rad = 0.0;
  /// At most this many Newton steps from the hint (a start that needs more is no warm start).
  int max_iterations = 8;
};

/// The trust for hints that are measurements of the same machine: 10 % of its size (base and
/// platform radii together) and 0.1 rad, no farther than the cold start's own guess typically
/// lies, and far less than the distance between two assembly modes; zero (never warm) when
/// the mechanism gives no size.
WarmStartTrust MeasuredPoseTrust(const Mechanism& mechanism);

/// Forward kinematics warm-started from `hint` (e.g. the row's measured pose, which lies near
/// the model's pose when the model is any good): its result is taken only when Newton
/// converges in the working assembly mode (Mechanism::InWorkingAssemblyMode) within `trust`
/// of the hint (its first step and its result); otherwise SolveForwardKinematics' cold start
/// decides and is returned. Either way the result depends on this row alone (no state is carried
/// from row to row). The warm and the cold solve reach the same assembled pose to round-off (last
/// bits).
ForwardKinematicsResult SolveForwardKinematicsNear(const Mechanism& mechanism,
                                                   const Eigen::VectorXd& inputs, const Pose& hint,
                                                   const WarmStartTrust& trust,
                                                   const ForwardKinematicsOptions& options = {});

/// d(pose delta)/d(q) at an assembled pose, 6 x N, by implicit differentiation of the
/// closure: J_T dT + J_q dq = 0. Nothing if J_T is singular there.
std::optional<Eigen::MatrixXd> ForwardKinematicsJacobian(const Mechanism& mechanism,
                                                         const Eigen::VectorXd& inputs,
                                                         const Pose& pose);

}  // namespace pkmcal
