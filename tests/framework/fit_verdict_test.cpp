// The fit verdict (fit_verdict.h, residual_noise.h): its distributions against closed forms,
// the trend test against a regression done by hand, and the verdict on simulated 3-PRS data
// with known noise: consistent when the declared noise is the true one, 3x too large when it
// is declared 3x too small; a residual trend flagged on the limb whose input is mis-scaled.
#include "pkmcal/framework/fit_verdict.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/residual_noise.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "support/test_machines.h"

using namespace pkmcal;

namespace {

/// r_i = a x_i + b - y_i: a straight-line fit over blocks a and b.
class Line final : public Constraint {
 public:
  Line(std::vector<double> x, std::vector<double> y) : x_(std::move(x)), y_(std::move(y)) {}
  std::string Name() const override { return "line"; }
  int NumResiduals() const override { return static_cast<int>(x_.size()); }
  std::vector<int> BlockSizes() const override { return {1, 1}; }
  std::vector<std::string> BlockRoles() const override { return {"a", "b"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    for (size_t i = 0; i < x_.size(); ++i) {
      residuals[i] = blocks[0][0] * x_[i] + blocks[1][0] - y_[i];
      if (jacobians && jacobians[0]) jacobians[0][i] = x_[i];
      if (jacobians && jacobians[1]) jacobians[1][i] = 1.0;
    }
  }

 private:
  std::vector<double> x_, y_;
};

prs3::Prs3Mechanism Nominal() {
  return prs3::Prs3Mechanism(prs3::NominalGeometry(testing::NominalDesign()));
}

struct Verdict {
  Calibration calibration;
  FitVerdict verdict;
};

// The seed's experiment (108 identification rows, ~1 mm errors, offset reflectors) in points
// form with `noise` on every reflector coordinate, calibrated with the whole plan, the noise
// declared as `declared` (0: none). `gain` scales the recorded input q1 by 1 / gain (the
// actuator moves `gain` times what its encoder says), and `bow` (m) adds bow (q1 / 0.075)^2 to
// it (an encoder nonlinearity).
Verdict Run(std::uint64_t seed, double noise, double declared, double gain = 1.0,
            double bow = 0.0) {
  ExperimentOptions options;
  options.perturb = 1e-3;
  options.noise_sigma = noise;
  options.seed = seed;
  SimulatedExperiment experiment = SimulateExperiment(Nominal(), options);
  auto data = std::make_shared<MeasurementSet>(experiment.identify);
  data->form = MeasurementForm::kPoints;
  for (Measurement& row : data->rows) {
    row.inputs[0] = row.inputs[0] / gain + bow * std::pow(row.inputs[0] / 0.075, 2);
  }
  CalibrationOptions calibration_options;
  calibration_options.refine = true;
  const prs3::Prs3Mechanism start = Nominal();
  Verdict out{Calibrate(start, data, GaussNewtonOptimizer(), calibration_options), {}};
  VerdictOptions verdict_options;
  if (declared > 0.0) {
    TrackerNoise tracker;
    tracker.sigma = declared;
    ExpectResidualVariances(start, *data, calibration_options, tracker, out.calibration.result);
    verdict_options.noise_declared = true;
  }
  out.verdict = AssessFit(out.calibration.result, *data, verdict_options);
  return out;
}

}  // namespace

TEST_CASE("Chi-squared and F tails against closed forms", "[verdict]") {
  // dof 2: P(X >= x) = exp(-x / 2); dof 4: exp(-x / 2) (1 + x / 2).
  for (double x : {0.1, 1.0, 5.991464547107979, 20.0}) {
    CHECK(ChiSquaredUpperTail(x, 2) == Approx(std::exp(-x / 2)).epsilon(1e-12));
    CHECK(ChiSquaredUpperTail(x, 4) == Approx(std::exp(-x / 2) * (1 + x / 2)).epsilon(1e-12));
    CHECK(ChiSquaredLowerTail(x, 2) == Approx(1 - std::exp(-x / 2)).epsilon(1e-12));
  }
  // Table values: chi2(1) at 0.95 is 1.959964^2; chi2(2) at 0.95 is -2 ln 0.05.
  CHECK(ChiSquaredQuantile(0.95, 1) ==
        Approx(1.959963984540054 * 1.959963984540054).epsilon(1e-10));
  CHECK(ChiSquaredQuantile(0.95, 2) == Approx(-2 * std::log(0.05)).epsilon(1e-10));
  // Large dof: mean dof, the quantile near dof + z sqrt(2 dof) (Wilson-Hilferty to 1e-3).
  const double k = 200, z = 2.326347874040841;  // the normal's 0.99 quantile
  const double wilson = k * std::pow(1 - 2 / (9 * k) + z * std::sqrt(2 / (9 * k)), 3);
  CHECK(ChiSquaredQuantile(0.99, k) == Approx(wilson).epsilon(1e-3));
  // F(2, d2): P(F >= x) = (1 + 2 x / d2)^(-d2 / 2).
  for (double d2 : {2.0, 7.0, 100.0}) {
    for (double x : {0.5, 3.0, 20.0}) {
      CHECK(FisherUpperTail(x, 2, d2) == Approx(std::pow(1 + 2 * x / d2, -d2 / 2)).epsilon(1e-10));
    }
  }
  CHECK(ChiSquaredUpperTail(0.0, 3) == 1.0);
  CHECK(ChiSquaredUpperTail(INFINITY, 3) == 0.0);
}

TEST_CASE("TestTrend: the F statistic of a regression done by hand", "[verdict]") {
  // q = -2..2, y = [1, 0, 0, 0, 1]: by symmetry y = a + c q^2; with t = q^2 (mean 2) Sxx = 14,
  // Sxy = 4, RSS0 = 1.2, RSS1 = 1.2 - 16 / 14 = 2 / 35; F = ((RSS0 - RSS1) / 2) / (RSS1 / 2)
  // = 20 on (2, 2) degrees of freedom, p = (1 + 20)^-1.
  Eigen::VectorXd q(5), y(5);
  q << -2, -1, 0, 1, 2;
  y << 1, 0, 0, 0, 1;
  const TrendTest test = TestTrend(y, q);
  REQUIRE(test.tested);
  CHECK(test.d1 == 2);
  CHECK(test.d2 == 2);
  CHECK(test.F == Approx(20.0).epsilon(1e-10));
  CHECK(test.p == Approx(1.0 / 21.0).epsilon(1e-10));
  // An input that never changes cannot be tested; one with two values has 1 degree of freedom.
  CHECK_FALSE(TestTrend(y, Eigen::VectorXd::Constant(5, 0.3)).tested);
  Eigen::VectorXd two(5);
  two << 0, 1, 0, 1, 0;
  CHECK(TestTrend(y, two).d1 == 1);
}

TEST_CASE("Verdict on simulated data: consistent with the true noise, not with a third of it",
          "[verdict][calibration]") {
  // 10 seeds, fixed (the outcome is deterministic). Each verdict is designed for a 1%
  // family-wise false-alarm rate over its 6 tested sub-problems (both tails, Bonferroni), so
  // a correct propagation lets at most one seed in ten be called inconsistent (it happened in
  // none when this was written); each sub-problem's scale stays within 0.8-1.25 of the noise
  // (~2.3 standard deviations of sqrt(chi2 / dof) on ~104 degrees of freedom).
  const double sigma = 5e-6;
  int consistent = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    CAPTURE(seed);
    const Verdict run = Run(seed, sigma, sigma);
    REQUIRE(run.verdict.noise.size() == 6);  // planar-linkages rests on limb-planes' estimates
    REQUIRE(run.verdict.untested.size() == 3);
    for (const NoiseTest& test : run.verdict.noise) {
      CAPTURE(test.where.stage, test.where.limb, test.ratio, test.dof);
      CHECK(test.ratio > 0.8);
      CHECK(test.ratio < 1.25);
    }
    consistent += run.verdict.NoiseConsistent() ? 1 : 0;
    CHECK(run.verdict.trends.empty());
  }
  CHECK(consistent >= 9);
  const Verdict low = Run(3, sigma, sigma / 3);
  CHECK_FALSE(low.verdict.NoiseConsistent());
  for (const NoiseTest& test : low.verdict.noise) {
    CAPTURE(test.where.stage, test.where.limb);
    CHECK(test.too_large);
    CHECK(test.ratio == Approx(3.0).epsilon(0.25));
  }
  const std::vector<std::string> lines = VerdictLines(low.verdict);
  REQUIRE_FALSE(lines.empty());
  CHECK_THAT(lines[0], Catch::Matchers::Contains("x the declared noise in stage '") &&
                           Catch::Matchers::Contains("limb") &&
                           Catch::Matchers::Contains("blunders or errors the model does not have"));
}

TEST_CASE("Verdict: an input nonlinearity the model lacks shows as a trend on its limb",
          "[verdict][calibration]") {
  const double sigma = 5e-6;
  const Verdict clean = Run(4, sigma, sigma);
  CHECK(clean.verdict.trends.empty());
  // 50 um of bow on q1 (10 sigma at the ends of its range).
  const Verdict bowed = Run(4, sigma, sigma, 1.0, 5e-5);
  REQUIRE_FALSE(bowed.verdict.trends.empty());
  for (const TrendFinding& finding : bowed.verdict.trends) {
    CAPTURE(finding.where.stage, finding.where.limb, finding.input, finding.test.F);
    CHECK(finding.where.limb == 1);
    CHECK(finding.input == 1);
  }
  bool named = false;
  for (const std::string& line : VerdictLines(bowed.verdict)) {
    named = named || (line.find("limb 1 follow q1") != std::string::npos);
  }
  CHECK(named);
  // Without declared noise the trend test still runs (it is scale-free).
  CHECK_FALSE(Run(4, sigma, 0.0, 1.0, 5e-5).verdict.trends.empty());
}

TEST_CASE("Verdict: an actuator gain the model lacks is caught by the noise test on its limb",
          "[verdict][calibration]") {
  // A 2% gain on actuator 1: the joint fit absorbs its part that is polynomial in q1 (so the
  // trend test need not see it), and leaves residuals several times the noise on limb 1 only.
  const double sigma = 5e-6;
  const Verdict gained = Run(4, sigma, sigma, 1.02);
  CHECK_FALSE(gained.verdict.NoiseConsistent());
  for (const NoiseTest& test : gained.verdict.noise) {
    CAPTURE(test.where.stage, test.where.limb, test.ratio);
    CHECK(test.too_large == (test.where.limb == 1 && test.where.stage == "limb-refinement"));
  }
  const std::vector<std::string> lines = VerdictLines(gained.verdict);
  REQUIRE_FALSE(lines.empty());
  CHECK_THAT(lines[0], Catch::Matchers::Contains("in stage 'limb-refinement', limb 1"));
}

TEST_CASE("Verdict: weak and correlated parameters of a line fit, against closed forms",
          "[verdict]") {
  // x = 10..14: slope and offset correlate by -mean(x) / sqrt(mean(x^2)) = -12 / sqrt(146);
  // sd(b) = s sqrt(mean(x^2) / (n var(x))) with s^2 = RSS / (n - 2).
  const std::vector<double> x = {10, 11, 12, 13, 14}, y = {1.0, 1.2, 1.1, 1.5, 1.4};
  CalibrationPlan plan;
  plan.initial().AddScalar("a", 0.0);
  plan.initial().AddScalar("b", 0.0);
  plan.AddStage({"line", {}, {"a", "b"}, {"a", "b"}, [&](const ParameterStore& parameters) {
                   std::vector<SubProblem> parts(1);
                   SubProblem& part = parts[0];
                   part.label = "all";
                   part.blocks->Add(parameters.Get("a"));
                   part.blocks->Add(parameters.Get("b"));
                   part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
                   part.problem->AddTerm(std::make_shared<Line>(x, y), {"a", "b"});
                   part.problem->SetFree("a");
                   part.problem->SetFree("b");
                   part.write_back = [](const ParameterStore& solved, ParameterStore& out) {
                     out.Put(solved.Get("a"));
                     out.Put(solved.Get("b"));
                   };
                   return parts;
                 }});
  const CalibrationResult result = RunPlan(plan, GaussNewtonOptimizer());
  const double a = result.parameters->Get("a").value[0], b = result.parameters->Get("b").value[0];
  double rss = 0.0;
  for (size_t i = 0; i < x.size(); ++i) rss += std::pow(a * x[i] + b - y[i], 2);
  const double s = std::sqrt(rss / 3.0), var_x = 2.0, mean_x2 = 146.0;
  const double sd_b = s * std::sqrt(mean_x2 / (5.0 * var_x));
  MeasurementSet no_rows;
  VerdictOptions options;
  options.sd_tolerance = 0.999 * sd_b;
  FitVerdict verdict = AssessFit(result, no_rows, options);
  REQUIRE(verdict.weak.size() == 1);
  CHECK(verdict.weak[0].name == "b");
  CHECK(verdict.weak[0].std_dev == Approx(sd_b).epsilon(1e-9));
  REQUIRE(verdict.correlated.size() == 1);
  CHECK(verdict.correlated[0].correlation == Approx(-12.0 / std::sqrt(146.0)).epsilon(1e-9));
  options.sd_tolerance = 1.001 * sd_b;
  options.correlation_limit = 0.995;
  verdict = AssessFit(result, no_rows, options);
  CHECK(verdict.weak.empty());
  CHECK(verdict.correlated.empty());
}
