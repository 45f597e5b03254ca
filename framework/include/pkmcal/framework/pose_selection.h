#pragma once
// Pose planning (`pkmcal plan-poses`, docs/pose-planning.md): which N of a set of candidate
// configurations to measure so that a mechanism's calibration plan is best determined.
//
// Every sub-problem l of every stage the plan runs has, at the nominal machine, an information
// matrix M_l(S) = sum over the chosen rows i in S of J_li^T J_li (J_li: the Jacobian rows of
// row i's residuals). The D-criterion sum_l log det M_l(S) starts the search (greedy from the
// empty set, then Fedorov exchanges in an order drawn from a seeded stream); exchanges on the
// predicted pose error over the workspace, sum_l trace(A_l M_l(S)^-1) (I-optimality, A_l the
// pose weight of a final sub-problem), finish it (SelectPoseOptimal). Only the generic framework
// interfaces are used (Mechanism, CalibrationPlan, CovarianceTracker, PredictPoseSigmas), so it
// works for every mechanism with a plan, plugins included.

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/pose_uncertainty.h"
#include "pkmcal/framework/random_stream.h"

namespace pkmcal {

/// One sub-problem of a design: information base + sum over chosen rows of J_i^T J_i.
struct DesignPart {
  std::string label;                  ///< "stage 'plane', limb 1"
  int parameters = 0;                 ///< n, the tangent size
  int residuals_per_row = 0;          ///< b, the rows of each candidate's block
  Eigen::MatrixXd base;               ///< n x n, information of residuals tied to no row
  std::vector<Eigen::MatrixXd> rows;  ///< per candidate: b x n
  /// Its weight in the criterion. PlanDesign gives 1 to the sub-problems whose estimates the
  /// calibration ends with (their stage writes a block no later stage writes) and 0 to the
  /// others, whose results only start later stages: they must be determined, but how well
  /// does not reach the calibrated machine.
  double weight = 1.0;
  /// The pose sensitivity of the calibrated machine to this part's parameters, averaged over
  /// the validation inputs of PlanDesign: mean of D_x^T D_x (n x n) for the position rows
  /// (m^2 per unit of the parameters squared) and the orientation rows (rad^2) of
  /// D_x = dT(x)/dtheta. Empty where not computed (weight 0, or no validation inputs).
  Eigen::MatrixXd position_weight, orientation_weight;
};

/// The fewest rows with which every part can be determined: max over parts of
/// ceil(n / b); `which` (optional) receives the label of the part that needs
/// the most.
int RowsNeeded(const std::vector<DesignPart>& parts, std::string* which = nullptr);

/// sum over parts of weight * log det(base + sum_{i in chosen} J_i^T J_i), each part's columns
/// scaled so that the mean information per candidate has unit diagonal, with a ridge of 1e-9 in
/// those units (a singular part counts ~ -20.7 per missing direction instead of -inf).
double DesignCriterion(const std::vector<DesignPart>& parts, const std::vector<int>& chosen);

/// The predicted mean squared position error over the validation inputs per unit residual
/// variance, sum over the parts with a pose weight of trace((P_l + L^2 O_l) M_l^-1)
/// (I-optimality; P_l, O_l: position_weight, orientation_weight, L: `orientation_length`
/// metres per radian; M_l as DesignCriterion's, with its ridge). +inf if a part is singular.
double PoseCriterion(const std::vector<DesignPart>& parts, const std::vector<int>& chosen,
                     double orientation_length = 0.0);

/// Progress of a long search: a phase ("greedy", "exchange"), steps done and in all.
using SelectionProgress = std::function<void(const std::string& phase, int done, int total)>;

struct SelectionOptions {
  int max_passes = 30;  ///< exchange passes over the chosen rows at most
  /// SelectPoseOptimal's orientation_length (PoseCriterion).
  double orientation_length = 0.0;
  SelectionProgress progress;
};

/// The `count` distinct candidates (indices into DesignPart::rows) that maximise
/// DesignCriterion: greedy, then exchanges until a whole pass improves nothing. A part of
/// weight 0 is not in the criterion, but if the result leaves one undetermined
/// (DesignDetermines), the search is run again with every weight 1. The chosen indices are
/// returned sorted. Throws Error if count exceeds the number of candidates.
std::vector<int> SelectDOptimal(const std::vector<DesignPart>& parts, int count,
                                RandomStream& random, const SelectionOptions& options = {});

/// The `count` distinct candidates that minimise PoseCriterion: SelectDOptimal's set, then
/// Fedorov exchanges on PoseCriterion (each swap the one that lowers it most) until a whole
/// pass improves nothing, never leaving a part undetermined. Without pose weights in `parts`,
/// SelectDOptimal's set. Sorted.
std::vector<int> SelectPoseOptimal(const std::vector<DesignPart>& parts, int count,
                                   RandomStream& random, const SelectionOptions& options = {});

/// Whether every part's information over `chosen` (whatever its weight) is regular (scaled
/// condition below kRankDeficientScaledCondition); otherwise `which` names the first part that is
/// not.
bool DesignDetermines(const std::vector<DesignPart>& parts, const std::vector<int>& chosen,
                      std::string* which = nullptr);

// --- On a mechanism ---------------------------------------------------------------------

/// The candidates fit to measure: forward kinematics converges in the working assembly mode,
/// and the closure's pose Jacobian is not near singular (its condition at most 100 times the
/// candidates' median, and below 1e8).
struct CandidateScreen {
  std::vector<int> usable;  ///< indices into the candidates
  int unreachable = 0;      ///< forward kinematics failed
  int near_singular = 0;
};
CandidateScreen ScreenCandidates(const Mechanism& mechanism,
                                 const std::vector<Eigen::VectorXd>& candidates);

/// The design of `mechanism`'s plan (CalibrationOptions: the whole plan with refine, the
/// staged steps alone without) over `candidates`: the plan run stage by stage on noise-free
/// measurements of the machine at every candidate (its solution is the machine itself), and
/// each sub-problem's Jacobian split into the candidates' row blocks. With `validation`
/// inputs, the parts of weight 1 get their pose weights there (central differences of forward
/// kinematics over each part's tangent coordinates, written back into the plan's parameters).
/// Throws Error if the mechanism has no plan or a part's residuals are not stacked row by row.
std::vector<DesignPart> PlanDesign(const Mechanism& mechanism,
                                   const std::vector<Eigen::VectorXd>& candidates,
                                   const CalibrationOptions& options,
                                   const std::vector<Eigen::VectorXd>& validation = {});

/// The noise model of the prediction: each sub-problem's residual variance (in the order
/// the plan's stages run, then its parts), as a calibration on `candidates` measured with
/// `sigma` metres of Gaussian noise on every reflector coordinate (reflectors at the
/// machine's frames, the stream seeded with `seed`) finds it: s^2 = |r|^2 / (m - n).
std::vector<std::vector<double>> PlanNoise(const Mechanism& mechanism,
                                           const std::vector<Eigen::VectorXd>& candidates,
                                           const CalibrationOptions& options, double sigma,
                                           std::uint64_t seed);

/// The predicted pose error at `at` of a calibration of `mechanism` measured at `chosen`
/// with the noise `noise` (PlanNoise): the plan's covariance (CovarianceTracker with those
/// variances, on noise-free data) pushed through forward kinematics (PredictPoseSigmas).
std::vector<PoseSigma> PredictDesign(const Mechanism& mechanism,
                                     const std::vector<Eigen::VectorXd>& chosen,
                                     const CalibrationOptions& options,
                                     const std::vector<std::vector<double>>& noise,
                                     const std::vector<Eigen::VectorXd>& at);

/// A regular design of `count` rows among `candidates` (only those in `usable`): the largest
/// grid of n^k <= count points (k inputs) over the usable candidates' bounding box, each point
/// replaced by the nearest usable candidate not taken yet (distances in units of each input's
/// span), topped up to `count` by a uniform draw from `random` among the rest. Sorted.
std::vector<int> RegularDesign(const std::vector<Eigen::VectorXd>& candidates,
                               const std::vector<int>& usable, int count, RandomStream& random);

}  // namespace pkmcal
