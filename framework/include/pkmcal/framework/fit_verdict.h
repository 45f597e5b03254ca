#pragma once
// The fit verdict: whether a calibration's residuals are what the declared tracker noise
// predicts, whether they still follow the inputs (an effect the model does not have), which
// parameters the data barely determine, and which priors the data pull hard against.
// docs/fit-verdict.md describes the tests and their false-alarm rates.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"

namespace pkmcal {

/// P(X >= x) and P(X <= x) for X chi-squared with `dof` degrees of freedom (dof > 0).
double ChiSquaredUpperTail(double x, double dof);
double ChiSquaredLowerTail(double x, double dof);
/// The x with P(X <= x) = p.
double ChiSquaredQuantile(double p, double dof);
/// P(F >= x) for F Fisher-distributed with (d1, d2) degrees of freedom.
double FisherUpperTail(double x, double d1, double d2);

/// Whether y follows q: y regressed on [1, q, q^2] against y on [1] alone; F = ((RSS0 -
/// RSS1) / d1) / (RSS1 / d2) with d1 = 2 (1 when q takes two values only), d2 = n - d1 - 1.
/// Not tested (tested = false) when q does not vary or d2 < 1.
struct TrendTest {
  bool tested = false;
  double F = 0.0, p = 1.0;
  int d1 = 0, d2 = 0;
};
TrendTest TestTrend(const Eigen::VectorXd& y, const Eigen::VectorXd& q);

struct VerdictOptions {
  bool noise_declared = false;  ///< fit.expected_variance is filled (residual_noise.h)
  double false_alarm = 0.01;    ///< family-wise, for each of the noise and the trend tests
  double sd_tolerance = 1e-3;   ///< m or rad: a larger standard deviation is flagged
  double correlation_limit = 0.95;
  /// Without declared noise: why, in the verdict's words (default: no --sigma).
  std::string noise_note;
};

struct FitPlace {
  std::string stage, label;
  int limb = 0;
};

/// chi^2 = sum r_i^2 / var(r_i) over a sub-problem's data residuals, dof = residuals minus
/// free parameters; `ratio` = sqrt(chi^2 / dof), the residuals' scale in declared noise.
struct NoiseTest {
  FitPlace where;
  int residuals = 0, parameters = 0, dof = 0;
  double chi2 = 0.0, ratio = 0.0, p_upper = 1.0, p_lower = 1.0;
  bool too_large = false, too_small = false;
};

struct TrendFinding {
  FitPlace where;
  int input = 0;   ///< 1-based: q1..qN
  int series = 0;  ///< which residual series (term and component) of the sub-problem
  TrendTest test;
};

struct WeakParameter {
  FitPlace where;
  std::string name;
  double std_dev = 0.0;
};

struct StrongCorrelation {
  FitPlace where;
  std::string first, second;
  double correlation = 0.0;
};

struct PriorTension {
  FitPlace where;
  PriorOutcome prior;
};

/// A sub-problem the noise and trend tests leave alone (FitRecord::inherited).
struct UntestedPart {
  FitPlace where;
  std::vector<std::string> inherited;
};

struct FitVerdict {
  VerdictOptions options;
  std::vector<NoiseTest> noise;      ///< every tested sub-problem
  double noise_level = 1.0;          ///< per-test level of each tail (Bonferroni)
  std::vector<TrendFinding> trends;  ///< flagged trends only
  int trend_tests = 0;
  std::vector<WeakParameter> weak;
  std::vector<StrongCorrelation> correlated;
  std::vector<PriorTension> tensions;
  std::vector<UntestedPart> untested;
  bool NoiseConsistent() const;
};

/// The verdict on `result`, a plan run on `data` (whose rows' inputs the trend test reads).
FitVerdict AssessFit(const CalibrationResult& result, const MeasurementSet& data,
                     const VerdictOptions& options);

/// The verdict in words, one line each, for the end of the calibrate table.
std::vector<std::string> VerdictLines(const FitVerdict& verdict);

}  // namespace pkmcal
