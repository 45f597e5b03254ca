#pragma once
// Staged identification plans: a mechanism plugin declares its calibration as stages, each a
// set of independent sub-problems (one per limb for the 3-PRS) over named parameter blocks,
// with the stages it depends on. A plan is a DAG of stages (held and ordered with Boost.Graph
// in calibration_plan.cpp). A stage's output is the next stage's starting point.

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/block_choices.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/fit_record.h"
#include "pkmcal/framework/identification_analysis.h"
#include "pkmcal/framework/least_squares_problem.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/parameter_covariance.h"

namespace pkmcal {

/// A plan that cannot run: a cycle, an unknown dependency, a block no earlier stage produces.
class PlanError : public Error {
 public:
  using Error::Error;
};

/// Data that do not determine a sub-problem's parameters (too few rows, a repeated
/// configuration, an input that never changes): names the stage, the limb and the parameters.
class DegenerateDataError : public Error {
 public:
  using Error::Error;
};

/// A calibration that did not reach a solution: a sub-problem stopped without converging
/// (PlanRunOptions::stop_unconverged), or an identified model that cannot assemble the rows it
/// was identified from. Names the stage and limb, or the row.
class ConvergenceError : public Error {
 public:
  using Error::Error;
};

/// One independent least-squares problem of a stage, with its own copies of the blocks it
/// needs (so sub-problems of a stage can be solved in any order, or concurrently).
struct SubProblem {
  std::string label;  ///< "limb 1"
  int limb = 0;       ///< 1-based limb number in reports (0: not per limb)
  std::unique_ptr<ParameterStore> blocks = std::make_unique<ParameterStore>();
  std::unique_ptr<LeastSquaresProblem> problem;
  /// Writes the solved blocks back into the plan's parameters.
  std::function<void(const ParameterStore& solved, ParameterStore& parameters)> write_back;
};

struct Stage {
  std::string name;
  std::vector<std::string> depends_on;  ///< stage names
  std::vector<std::string> consumes;    ///< blocks of the plan's parameters it reads
  std::vector<std::string> produces;    ///< blocks it writes
  /// Builds the stage's sub-problems from the parameters as the earlier stages left them.
  std::function<std::vector<SubProblem>(const ParameterStore& parameters)> build;
};

class CalibrationPlan {
 public:
  /// The starting values of every block (e.g. the nominal geometry).
  ParameterStore& initial() { return initial_; }
  const ParameterStore& initial() const { return initial_; }
  void AddStage(Stage stage) { stages_.push_back(std::move(stage)); }
  const std::vector<Stage>& stages() const { return stages_; }

  /// Throws PlanError naming the fault: a duplicated stage name, an unknown dependency, a
  /// cycle (naming its stages), or a consumed block that neither the initial values nor a
  /// stage the consumer depends on (transitively) produces.
  void Validate() const;
  /// Stage indices in an order where every stage follows its dependencies (declaration
  /// order among independent stages). Validates first.
  std::vector<int> Order() const;

 private:
  ParameterStore initial_;
  std::vector<Stage> stages_;
};

struct SubProblemReport {
  std::string label;
  int limb = 0;
  SolverSummary summary;
  IdentificationAnalysis analysis;
  /// Tangent-coordinate standard deviations grouped by block (the report's `std_dev`).
  std::vector<std::pair<std::string, std::vector<double>>> std_dev_by_block;
  /// With PlanRunOptions::loss set (empty otherwise), at the solution, per row of
  /// PlanRunOptions::data: the norm of the row's residual block (LeastSquaresProblem::
  /// SetRowLoss) and its weight rho' (no weights where the loss function gave no loss).
  std::vector<double> row_residual_norms, row_weights;
  int row_block_size = 0;            ///< residuals per row in this sub-problem
  FitRecord fit;                     ///< residuals and correlations for the fit verdict
  std::vector<std::string> fixed;    ///< blocks PlanRunOptions::choices kept at their start
  std::vector<PriorOutcome> priors;  ///< the priors PlanRunOptions::choices put on it
};

struct StageReport {
  std::string name;
  std::vector<SubProblemReport> parts;
};

struct CalibrationResult {
  std::unique_ptr<ParameterStore> parameters;
  std::vector<StageReport> stages;
  /// The joint covariance of every identified parameter (parameter_covariance.h), with
  /// PlanRunOptions::covariance (empty otherwise).
  ParameterCovariance covariance;
};

class ThreadPool;

struct PlanRunOptions {
  SolverOptions solver;
  /// Solves the independent sub-problems of a stage concurrently on this pool when the
  /// optimizer is thread-safe and the stage is large enough to gain from it (at least
  /// `parallel_min_residuals` residuals in all): a 108-pose 3-PRS stage takes tens of
  /// microseconds, less than waking threads costs. Results are identical to a serial run.
  ThreadPool* pool = nullptr;
  int parallel_min_residuals = 20000;
  /// Throw ConvergenceError, naming the stage and limb, after the first stage with a
  /// sub-problem that did not converge (max-iterations or a failure), instead of going on
  /// from its result: the later stages would start from whatever it left.
  bool stop_unconverged = false;
  /// The rows the plan's constraints were built on, for messages: a constraint whose
  /// residual count is a multiple of the row count is taken to stack its residuals row by
  /// row (every constraint made with plan_building.h's helpers does), so a bad residual
  /// names its row's id and file line.
  std::shared_ptr<const MeasurementSet> data;
  /// A residual larger than this (m or rad) at a sub-problem's start is no measurement
  /// error but a bad value in the data: InputError naming the row. Non-finite residuals
  /// are always refused. Calibrate sets it from the machine's size.
  double absurd_residual = std::numeric_limits<double>::infinity();
  /// A robust loss on each sub-problem's row blocks (LeastSquaresProblem::SetRowLoss over the
  /// rows of `data`), by stage name and limb; unset, or a null loss, leaves plain squares.
  std::function<std::shared_ptr<const RobustLoss>(const std::string& stage, int limb)> loss;
  /// Record CalibrationResult::covariance (parameter_covariance.h). It rebuilds each stage
  /// twice per inherited tangent coordinate: several times the cost of the solve itself, so
  /// only runs that report it (`calibrate --report`) ask for it.
  bool covariance = false;
  /// With `covariance` and `data`: the plan remade on other data (the mechanism's
  /// MakeCalibrationPlan; Calibrate sets it), so that the covariance takes the noise of each
  /// measured row's pose as shared by every sub-problem that reads the row
  /// (parameter_covariance.h). Unset: each sub-problem's noise is its own.
  Replan replan;
  /// With `replan`, the pose noise of pose-form rows (parameter_covariance.h; Calibrate fills
  /// in the platform radius).
  PoseFormNoise pose_form_noise;
  /// Blocks to keep at their start and priors (block_choices.h), applied to each sub-problem
  /// after its stage builds it. A sub-problem left with nothing free is not solved. A pattern
  /// that matches no block of the plan is an Error naming it.
  BlockChoices choices;
};

/// Runs the plan's stages in order with `optimizer`. Throws DegenerateDataError before
/// solving a sub-problem whose data do not determine its parameters, InputError (or Error
/// when no row can be named) for a non-finite or absurd residual at a sub-problem's start,
/// ConvergenceError for an unconverged sub-problem when options.stop_unconverged, and
/// PlanError for a plan that cannot run.
CalibrationResult RunPlan(const CalibrationPlan& plan, const Optimizer& optimizer,
                          const PlanRunOptions& options = {});

}  // namespace pkmcal
