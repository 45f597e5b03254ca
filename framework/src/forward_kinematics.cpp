#include "pkmcal/framework/forward_kinematics.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

namespace pkmcal {
namespace {

// LU with partial pivoting of a 6 x 6 matrix in a plain row-major array, its loops unrolled:
// a fifth of the instructions of Eigen's dynamic-stride kernel, whose reciprocal-condition
// estimate also cost more than the closure.
struct Lu6 {
  double a[6][6];      // L (unit, below the diagonal) and U of P J = L U
  int perm[6];         // step k exchanged rows k and perm[k]
  double norm1 = 0.0;  // ||J||_1, the largest column sum of |J|
  bool zero_pivot = false;

  explicit Lu6(const Matrix6d& J) {
#pragma GCC unroll 6
    for (int c = 0; c < 6; ++c) {
      double column = 0.0;
#pragma GCC unroll 6
      for (int r = 0; r < 6; ++r) {
        a[r][c] = J(r, c);
        column += std::abs(J(r, c));
      }
      norm1 = std::max(norm1, column);
    }
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k) {
      int p = k;
      double best = std::abs(a[k][k]);
#pragma GCC unroll 6
      for (int i = k + 1; i < 6; ++i) {
        const double v = std::abs(a[i][k]);
        if (v > best) {
          best = v;
          p = i;
        }
      }
      perm[k] = p;
      if (p != k) {
#pragma GCC unroll 6
        for (int j = 0; j < 6; ++j) std::swap(a[k][j], a[p][j]);
      }
      if (!(best > 0.0)) {
        zero_pivot = true;
        return;
      }
      const double inverse = 1.0 / a[k][k];
#pragma GCC unroll 6
      for (int i = k + 1; i < 6; ++i) {
        const double l = a[i][k] * inverse;
        a[i][k] = l;
#pragma GCC unroll 6
        for (int j = k + 1; j < 6; ++j) a[i][j] -= l * a[k][j];
      }
    }
  }

  // True when the reciprocal condition number of J is certainly above `threshold`:
  // |T^-1| <= M(T)^-1 entrywise for a triangular T and its comparison matrix M(T)
  // (|diagonal|, -|off-diagonal|), so one triangular solve with each factor bounds
  // ||J^-1||_1 <= ||U^-1||_1 ||L^-1||_1 from above. Eigen's estimate never exceeds
  // ||J^-1||_1, so where this holds its test passes too; where not, the estimate decides.
  bool CertainlyAbove(double threshold) const {
    if (zero_pivot || !std::isfinite(norm1)) return false;
    double x[6];
    double u_bound = 0.0, l_bound = 0.0;
    // Column sums of M(U)^-1: M(U)^T x = 1, forward (U^T is lower triangular).
#pragma GCC unroll 6
    for (int j = 0; j < 6; ++j) {
      double sum = 1.0;
#pragma GCC unroll 6
      for (int i = 0; i < j; ++i) sum += std::abs(a[i][j]) * x[i];
      x[j] = sum / std::abs(a[j][j]);
      u_bound = std::max(u_bound, x[j]);
    }
    // The same for the unit lower factor: M(L)^T is upper triangular.
#pragma GCC unroll 6
    for (int j = 5; j >= 0; --j) {
      double sum = 1.0;
#pragma GCC unroll 6
      for (int i = j + 1; i < 6; ++i) sum += std::abs(a[i][j]) * x[i];
      x[j] = sum;
      l_bound = std::max(l_bound, x[j]);
    }
    // A factor 2 covers the round-off of the bound itself.
    return 2.0 * norm1 * u_bound * l_bound * threshold < 1.0;
  }

  // J^-1 b with the factors.
  Vector6d Solve(const Vector6d& b) const {
    double y[6];
#pragma GCC unroll 6
    for (int i = 0; i < 6; ++i) y[i] = b[i];
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k) std::swap(y[k], y[perm[k]]);
#pragma GCC unroll 6
    for (int i = 1; i < 6; ++i) {
#pragma GCC unroll 6
      for (int j = 0; j < i; ++j) y[i] -= a[i][j] * y[j];
    }
    Vector6d x;
#pragma GCC unroll 6
    for (int i = 5; i >= 0; --i) {
      double sum = y[i];
#pragma GCC unroll 6
      for (int j = i + 1; j < 6; ++j) sum -= a[i][j] * x[j];
      x[i] = sum / a[i][i];
    }
    return x;
  }
};

}  // namespace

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
  // Chord steps: once a Newton step is below options.chord_radius (m or rad), the pose is so close
  // to the solution that the closure Jacobian barely changes over the remaining steps, and
  // the following steps reuse its factorization (no Jacobian, no new LU). Their error
  // contracts linearly by about the relative change of J over the distance covered (~1e-4
  // per step from 1e-5 m), against Newton's quadratic rate, for one more closure
  // evaluation at most. A chord step that does not at least halve the previous step goes
  // back to Newton. Only the bound's factorization is kept (where Eigen's estimate decides,
  // every step is a Newton step).
  std::optional<Lu6> lu;
  bool chord = false;        // the next step reuses the factorization
  bool after_chord = false;  // the pose is a chord step's
  double previous_step = 0.0;
  bool small_step = false;
  for (;;) {
    // After a negligible step this evaluation is the last (it decides acceptance), and a
    // chord step reuses the factorization: no Jacobian is wanted.
    jacobians.J_c_pose = small_step || chord ? nullptr : &J;
    mechanism.EvaluateClosure(inputs, result.pose, &c, jacobians);
    result.residual_norm = c.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(result.residual_norm)) {
      result.status = ForwardKinematicsStatus::kNotConverged;
      return result;
    }
    // After a chord step a small residual is no stop: the pose may still be a few times
    // the residual off (a residual of 1e-15 m is ~5e-15 rad at a lever of 0.2 m), where
    // Newton's quadratic step would have landed on round-off; the step test below decides.
    if ((!after_chord && result.residual_norm <= options.exact_residual) || small_step) {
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
    Vector6d step;
    if (chord) {
      step = -lu->Solve(c);
    } else {
      // The reciprocal condition estimate guards against a singular configuration; a cheap
      // bound from the factors spares it where the matrix is certainly far from singular.
      lu.emplace(J);
      if (lu->CertainlyAbove(1e-14)) {
        step = -lu->Solve(c);
      } else {
        lu.reset();
        const Eigen::PartialPivLU<Matrix6d> exact(J);
        if (!(exact.rcond() > 1e-14)) {
          result.status = ForwardKinematicsStatus::kSingular;
          return result;
        }
        step = -exact.solve(c);
      }
    }
    if (result.iterations == 0 &&
        (step.head<3>().lpNorm<Eigen::Infinity>() > options.first_step_position ||
         step.tail<3>().lpNorm<Eigen::Infinity>() > options.first_step_rotation)) {
      result.status = ForwardKinematicsStatus::kNotConverged;
      return result;
    }
    result.pose = RetractPose(result.pose, step);
    ++result.iterations;
    const double step_norm = step.lpNorm<Eigen::Infinity>();
    small_step = step_norm <= options.step_tolerance;
    after_chord = chord;
    if (chord) {
      // The error left after a chord step is about the step times the contraction seen,
      // step / previous step: a negligible step is one that leaves round-off (~1e-17).
      small_step = small_step && step_norm * step_norm <= 1e-17 * previous_step;
    }
    if (chord && !(step_norm <= 0.5 * previous_step)) {
      chord = false;  // not contracting: the next step is Newton's
    } else if (!chord) {
      chord = lu.has_value() && options.chord_radius > 0.0 && step_norm <= options.chord_radius;
    }
    previous_step = step_norm;
  }
}

WarmStartTrust MeasuredPoseTrust(const Mechanism& mechanism) {
  WarmStartTrust trust;
  const double size = mechanism.BaseRadius() + mechanism.PlatformRadius();
  if (std::isfinite(size) && size > 0.0) {
    trust.position_m = 0.1 * size;
    trust.rotation_rad = 0.1;
  }
  return trust;
}

ForwardKinematicsResult SolveForwardKinematicsNear(const Mechanism& mechanism,
                                                   const Eigen::VectorXd& inputs, const Pose& hint,
                                                   const WarmStartTrust& trust,
                                                   const ForwardKinematicsOptions& options) {
  // Newton's retraction keeps the start's rotation as rotation: a hint that is no rotation
  // (to round-off) would stay none.
  const bool rotation = (hint.rotation.transpose() * hint.rotation - Eigen::Matrix3d::Identity())
                            .lpNorm<Eigen::Infinity>() <= 1e-12;
  if (rotation && trust.position_m > 0.0 && trust.rotation_rad > 0.0 && trust.max_iterations > 0) {
    ForwardKinematicsOptions warm_options = options;
    warm_options.max_iterations = std::min(options.max_iterations, trust.max_iterations);
    warm_options.first_step_position = std::min(options.first_step_position, trust.position_m);
    warm_options.first_step_rotation = std::min(options.first_step_rotation, trust.rotation_rad);
    // The hint lies within the model's error of the solution: chord steps finish it.
    if (warm_options.chord_radius == 0.0) warm_options.chord_radius = 1e-3;
    ForwardKinematicsResult warm =
        SolveForwardKinematicsFrom(mechanism, inputs, hint, warm_options);
    // converged() includes the working-assembly-mode test; the distance test keeps a hint
    // from pulling Newton to a far root (a hint far from the model's pose starts cold).
    // The angle between two rotations from ||A - B||_F^2 = 8 sin^2(angle / 2).
    const double half = std::sin(0.5 * trust.rotation_rad);
    if (warm.converged() && (warm.pose.position - hint.position).norm() <= trust.position_m &&
        (warm.pose.rotation - hint.rotation).squaredNorm() <= 8.0 * half * half) {
      warm.warm = true;
      return warm;
    }
  }
  return SolveForwardKinematics(mechanism, inputs, options);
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
