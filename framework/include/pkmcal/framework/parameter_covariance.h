#pragma once
// The joint covariance of every parameter a plan identifies, in the tangent coordinates its
// reports name ("limb1.n[1]"), with what a later stage inherits from an earlier one
// propagated through the stage chain by implicit differentiation (docs/uncertainty.md).

#include <Eigen/Core>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pkmcal {

struct SubProblem;
struct Stage;
class ParameterStore;
class CalibrationPlan;
struct MeasurementSet;

/// The plan remade on other data (the mechanism's MakeCalibrationPlan with the same options).
using Replan =
    std::function<std::unique_ptr<CalibrationPlan>(std::shared_ptr<const MeasurementSet> data)>;

/// The pose noise of pose-form rows (no reflector points), per coordinate: `sigma` (m) of each
/// position coordinate, `sigma_rad` (rad) of the orientation about each axis. Either or both
/// may be declared (`calibrate --sigma`, `--sigma-rad`); their ratio is then the declared one,
/// else sigma_rad = sigma / platform_radius (the orientation noise of a pose fitted to
/// reflectors that far from its centre). A declared level is taken as known; with neither, the
/// common scale is estimated from the residuals as the tracker sigma of points-form rows.
struct PoseFormNoise {
  double sigma = 0.0;            ///< m; 0: not declared
  double sigma_rad = 0.0;        ///< rad; 0: not declared
  double platform_radius = 0.0;  ///< m, for the ratio when not both are declared
};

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
///
/// Constructed with the measured rows and `replan`, the noise is that of each row's measured
/// pose (6 sources per row, shared by every sub-problem of every stage that reads the row):
/// a sub-problem's own term is -(J^T J)^-1 J^T K L over them, K the derivative of its
/// residuals with respect to their rows' poses (central differences of the plan remade on
/// moved poses), L the factor of a row's pose covariance per unit tracker noise
/// (MeasuredPoseCovariance; in pose form diag(1, 1, 1, rho) of PoseFormNoise's ratio). The
/// tracker noise (one sigma; in pose form the position sigma, unless declared) is estimated at
/// the end from every such sub-problem's residuals, their expected squared norms computed with
/// what they inherit. Sub-problems whose residuals do not stack row by row keep sources of
/// their own, as without the rows; beyond kMaxSharedNoiseRows rows (the factor grows with
/// rows x parameters) all do.
class CovarianceTracker {
 public:
  static constexpr int kMaxSharedNoiseRows = 20000;
  CovarianceTracker() = default;
  CovarianceTracker(std::shared_ptr<const MeasurementSet> data, Replan replan,
                    const PoseFormNoise& pose_form = {});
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
  // The shared pose noise: sources [0, 6 rows), unit tracker noise until Result scales them.
  std::shared_ptr<const MeasurementSet> data_;
  Replan replan_;
  std::vector<Eigen::Matrix<double, 6, 6>> row_factor_;  ///< L per row
  int shared_sources_ = 0;
  /// The shared sources' variance when declared (pose-form rows with --sigma or --sigma-rad);
  /// negative: estimated from the residuals.
  double declared_variance_ = -1.0;
  struct Moment {
    double squared_norm = 0, dof = 0;  ///< |r|^2 and m - n at the solution
    double expected = 0;      ///< E|r|^2 per unit tracker variance, what it inherits included
    double expected_own = 0;  ///< the same from its own rows' noise alone
  };
  std::vector<Moment> moments_;
  /// The tracker noise variance (m^2), from moments_.
  double SharedNoiseVariance() const;
};

}  // namespace pkmcal
