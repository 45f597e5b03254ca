#pragma once
// The joint covariance of every parameter a plan identifies, in the tangent coordinates its
// reports name ("limb1.n[1]"), with what a later stage inherits from an earlier one
// propagated through the stage chain by implicit differentiation (docs/uncertainty.md).

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

namespace pkmcal {

struct SubProblem;
struct Stage;
class ParameterStore;

struct ParameterCovariance {
  std::vector<std::string> parameters;  ///< one per tangent coordinate
  Eigen::MatrixXd matrix;               ///< parameters.size() square (m^2, m rad, rad^2)
  bool empty() const { return parameters.empty(); }
  /// The index of `name` in `parameters`, -1 if absent.
  int IndexOf(const std::string& name) const;
};

/// Accumulates the covariance stage by stage, over the plan's blocks (the blocks of its
/// initial values, in their tangent coordinates at the current values). Each block's estimate
/// is kept as a linear map of independent unit-variance noise sources (a factor F with
/// Cov = F F^T). A stage's sub-problem l, solved for theta_l, adds its own sources
/// chol(s_l^2 (J_l^T J_l)^-1) and inherits the factor of every earlier estimate P it reads
/// through B_l = -(J_l^T J_l)^-1 J_l^T dr_l/dP; the blocks it writes back, G(theta, P), carry
/// dG/dtheta (A + B dP) + dG/dP dP. dr_l/dP, dG/dP and dG/dtheta are central finite
/// differences: the stage rebuilt from the perturbed P with the solved values put back.
class CovarianceTracker {
 public:
  /// After a stage's sub-problems are solved, before their write-back: the stage, the plan's
  /// parameters it was built from, and every part's problem at its solution. Parts with
  /// nothing free, or whose normal matrix is singular, add no sources of their own.
  /// `variances` (optional, one per part; a negative entry: not given) replaces a part's
  /// residual variance s^2, otherwise estimated from its residuals: a known noise model
  /// (pose planning predicts from noise-free data, pose_selection.h).
  void AddStage(const Stage& stage, const ParameterStore& before,
                const std::vector<SubProblem>& parts, const std::vector<double>& variances = {});
  ParameterCovariance Result() const;

 private:
  struct Estimate {
    std::vector<std::string> names;  ///< the block's tangent coordinate names
    Eigen::MatrixXd factor;          ///< tangent size x (sources when it was made)
  };
  std::vector<std::string> order_;  ///< blocks in the order first estimated
  std::map<std::string, Estimate> estimates_;
  int sources_ = 0;
};

}  // namespace pkmcal
