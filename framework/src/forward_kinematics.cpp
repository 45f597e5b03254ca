#include "pkmcal/framework/forward_kinematics.h"

#include <fmt/format.h>

#include <Eigen/LU>

namespace pkmcal {

std::string ForwardKinematicsResult::Describe() const {
  switch (status) {
    case ForwardKinematicsStatus::kConverged:
      return fmt::format("converged in {} iterations", iterations);
    case ForwardKinematicsStatus::kNotConverged:
      return fmt::format(
          "did not converge in {} iterations (closure residual {:.3g} m): "
          "the inputs may be unreachable",
          iterations, residual_norm);
    case ForwardKinematicsStatus::kSingular:
      return fmt::format("singular closure Jacobian after {} iterations", iterations);
    case ForwardKinematicsStatus::kOtherAssemblyMode:
      return "converged to another assembly mode than the working one";
  }
  return "unknown status";
}

ForwardKinematicsResult SolveForwardKinematics(const Mechanism& mechanism,
                                               const Eigen::VectorXd& inputs,
                                               const ForwardKinematicsOptions& options) {
  return SolveForwardKinematicsFrom(mechanism, inputs, mechanism.InitialGuess(inputs), options);
}

ForwardKinematicsResult SolveForwardKinematicsFrom(const Mechanism& mechanism,
                                                   const Eigen::VectorXd& inputs, const Pose& start,
                                                   const ForwardKinematicsOptions& options) {
  ForwardKinematicsResult result;
  result.pose = start;
  Vector6d c;
  Matrix6d J;
  ClosureJacobians jacobians;
  jacobians.J_c_pose = &J;
  bool small_step = false;
  for (;;) {
    mechanism.EvaluateClosure(inputs, result.pose, &c, jacobians);
    result.residual_norm = c.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(result.residual_norm)) {
      result.status = ForwardKinematicsStatus::kNotConverged;
      return result;
    }
    if (result.residual_norm <= options.exact_residual || small_step) {
      if (result.residual_norm > options.accepted_residual) {
        result.status = ForwardKinematicsStatus::kNotConverged;
      } else {
        result.status = mechanism.InWorkingAssemblyMode(inputs, result.pose)
                            ? ForwardKinematicsStatus::kConverged
                            : ForwardKinematicsStatus::kOtherAssemblyMode;
      }
      return result;
    }
    if (result.iterations >= options.max_iterations) {
      result.status = ForwardKinematicsStatus::kNotConverged;
      return result;
    }
    const Eigen::PartialPivLU<Matrix6d> lu(J);
    // The reciprocal condition estimate guards against a singular configuration.
    if (!(lu.rcond() > 1e-14)) {
      result.status = ForwardKinematicsStatus::kSingular;
      return result;
    }
    const Vector6d step = -lu.solve(c);
    result.pose = RetractPose(result.pose, step);
    ++result.iterations;
    small_step = step.lpNorm<Eigen::Infinity>() <= options.step_tolerance;
  }
}

std::optional<Eigen::MatrixXd> ForwardKinematicsJacobian(const Mechanism& mechanism,
                                                         const Eigen::VectorXd& inputs,
                                                         const Pose& pose) {
  Vector6d c;
  Matrix6d J_pose;
  Eigen::MatrixXd J_inputs;
  ClosureJacobians jacobians;
  jacobians.J_c_pose = &J_pose;
  jacobians.J_c_inputs = &J_inputs;
  mechanism.EvaluateClosure(inputs, pose, &c, jacobians);
  const Eigen::PartialPivLU<Matrix6d> lu(J_pose);
  if (!(lu.rcond() > 1e-14)) return std::nullopt;
  return Eigen::MatrixXd(-lu.solve(J_inputs));
}

}  // namespace pkmcal
