#pragma once
// Calibration on data with blunders (a real tracker's: a reflector occluded, a beam break, a
// row typed twice), for any mechanism and optimizer. A row is one measured configuration, and
// a blunder in one reflector spoils every residual of that row in every stage, so rows are
// screened over the whole plan (docs/robust.md):
//
//  1. the plan on all rows, plain least squares;
//  2. the same rows again from that estimate with a Cauchy loss on each sub-problem's row
//     blocks, of scale 2.385 (the Cauchy constant of 95 % efficiency) times that sub-problem's
//     robust noise scale (below) times sqrt(residuals per row): a redescending weight, so a
//     blunder loses its influence;
//  3. every row's residual block in every stage and limb, at the current estimate, normalised
//     by that sub-problem's robust scale: sigma^2 = median over the rows of |r_row|^2 / the
//     median of chi^2 with k degrees of freedom (k residuals per row), as the median absolute
//     deviation is for k = 1. A row whose normalised residual exceeds `threshold` (5: the
//     equivalent normal deviate of the same chi^2_k tail probability) anywhere is a blunder;
//  4. the plan rerun on the other rows, from the user's start, with plain least squares (so on
//     clean data the estimate is the plain one); back to 3 with its estimate, until the rows
//     rejected are the rows left out (a fixed point), at most `max_passes` refits.

#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/optimizer.h"

namespace pkmcal {

struct RobustOptions {
  double threshold = 5.0;          ///< normalised residual (equivalent sigmas) of a blunder
  int max_passes = 10;             ///< refits on the kept rows at most
  double cauchy_constant = 2.385;  ///< the M-estimation pass's scale, in robust sigmas
  double min_sigma = 1e-9;         ///< floor of a robust scale (m): noise-free data
};

/// One row found to be a blunder, where its normalised residual is largest.
struct RowOutlier {
  int row = 0;  ///< index into the data's rows (file order)
  std::string id;
  int line = 0;  ///< its 1-based line in the file
  std::string stage;
  int limb = 0;
  double residual = 0.0;    ///< norm of its residual block there (m or rad)
  double normalised = 0.0;  ///< equivalent normal deviate; with a loss, the final weight
};

/// Each row's residual block in one sub-problem of a plan at given parameters.
struct RowResiduals {
  std::string stage;
  int limb = 0;
  int block_size = 0;         ///< residuals per row
  std::vector<double> norms;  ///< |r_row|, per row
};

/// Every stage's sub-problems built at `parameters` (no solve) and their rows' residual norms,
/// for a plan built on `rows` rows.
std::vector<RowResiduals> EvaluatePlanRows(const CalibrationPlan& plan,
                                           const ParameterStore& parameters, int rows);

/// The robust scale of one sub-problem (per residual, m or rad), floored at min_sigma.
double RobustSigma(const RowResiduals& rows, double min_sigma);

/// The normal deviate with the same upper tail probability as chi^2_k at `squared` (k = 1:
/// the square root): how many sigmas a row's block is off.
double EquivalentDeviate(double squared, int k);

struct RobustCalibration {
  Calibration calibration;           ///< the final estimate (a plain fit on the kept rows)
  std::vector<RowOutlier> outliers;  ///< in file order
  int rows_used = 0;
  int refits = 0;
  bool fixed_point = true;  ///< false: max_passes ran out (the last refit is kept)
};

/// The procedure above. Throws what Calibrate throws; DegenerateDataError if the kept rows no
/// longer determine a sub-problem.
RobustCalibration CalibrateRobust(const Mechanism& start,
                                  std::shared_ptr<const MeasurementSet> data,
                                  const Optimizer& optimizer,
                                  const CalibrationOptions& options = {},
                                  const PlanRunOptions& run_options = {},
                                  const RobustOptions& robust = {});

/// The rows of a calibration with a loss (PlanRunOptions::loss) whose weight in some
/// sub-problem ended below `below`, in file order, each where its weight is smallest
/// (`normalised` holds that weight).
std::vector<RowOutlier> LowWeightRows(const CalibrationResult& result, const MeasurementSet& data,
                                      double below = 0.1);

}  // namespace pkmcal
