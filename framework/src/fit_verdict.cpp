#include "pkmcal/framework/fit_verdict.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>
#include <cmath>
#include <limits>

namespace pkmcal {

double ChiSquaredUpperTail(double x, double dof) {
  if (!(x > 0.0)) return 1.0;
  if (!std::isfinite(x)) return 0.0;
  return boost::math::cdf(boost::math::complement(boost::math::chi_squared(dof), x));
}

double ChiSquaredLowerTail(double x, double dof) {
  if (!(x > 0.0)) return 0.0;
  if (!std::isfinite(x)) return 1.0;
  return boost::math::cdf(boost::math::chi_squared(dof), x);
}

double ChiSquaredQuantile(double p, double dof) {
  return boost::math::quantile(boost::math::chi_squared(dof), p);
}

double FisherUpperTail(double x, double d1, double d2) {
  if (!(x > 0.0)) return 1.0;
  if (!std::isfinite(x)) return 0.0;
  return boost::math::cdf(boost::math::complement(boost::math::fisher_f(d1, d2), x));
}

TrendTest TestTrend(const Eigen::VectorXd& y, const Eigen::VectorXd& q) {
  TrendTest test;
  const Eigen::Index n = y.size();
  if (n != q.size() || n < 3) return test;
  const double mean = q.mean();
  const double spread = std::sqrt((q.array() - mean).square().sum() / static_cast<double>(n));
  if (!(spread > 0.0) || !std::isfinite(spread)) return test;
  // Centred and scaled, so that [1, t, t^2] is well conditioned.
  const Eigen::ArrayXd t = (q.array() - mean) / spread;
  Eigen::MatrixXd X(n, 3);
  X.col(0).setOnes();
  X.col(1) = t.matrix();
  X.col(2) = t.square().matrix();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  qr.setThreshold(1e-10);
  const int rank = static_cast<int>(qr.rank());
  const double rss0 = (y.array() - y.mean()).square().sum();
  const double rss1 = (y - X * qr.solve(y)).squaredNorm();
  test.d1 = rank - 1;
  test.d2 = static_cast<int>(n) - rank;
  if (test.d1 < 1 || test.d2 < 1) return test;
  test.tested = true;
  if (!(rss0 > 0.0)) return test;  // y constant: no trend
  test.F = rss1 > 0.0 ? ((rss0 - rss1) / test.d1) / (rss1 / test.d2)
                      : std::numeric_limits<double>::infinity();
  test.p = FisherUpperTail(test.F, test.d1, test.d2);
  return test;
}

bool FitVerdict::NoiseConsistent() const {
  return std::none_of(noise.begin(), noise.end(),
                      [](const NoiseTest& t) { return t.too_large || t.too_small; });
}

FitVerdict AssessFit(const CalibrationResult& result, const MeasurementSet& data,
                     const VerdictOptions& options) {
  FitVerdict verdict;
  verdict.options = options;
  // Noise: one chi-squared test per sub-problem, both tails, Bonferroni over all of them.
  for (const StageReport& stage : result.stages) {
    for (const SubProblemReport& part : stage.parts) {
      const FitPlace where{stage.name, part.label, part.limb};
      const FitRecord& fit = part.fit;
      if (!fit.inherited.empty()) {
        verdict.untested.push_back({where, fit.inherited});
      } else if (options.noise_declared && fit.expected_variance.size() == fit.residuals.size()) {
        NoiseTest test;
        test.where = where;
        for (Eigen::Index i = 0; i < fit.residuals.size(); ++i) {
          const double v = fit.expected_variance[i];
          if (!(v > 0.0) || !std::isfinite(v)) continue;
          test.chi2 += fit.residuals[i] * fit.residuals[i] / v;
          ++test.residuals;
        }
        test.parameters = fit.parameters;
        test.dof = test.residuals - test.parameters;
        if (test.dof > 0) {
          test.ratio = std::sqrt(test.chi2 / test.dof);
          test.p_upper = ChiSquaredUpperTail(test.chi2, test.dof);
          test.p_lower = ChiSquaredLowerTail(test.chi2, test.dof);
          verdict.noise.push_back(test);
        }
      }
      // Weakly determined parameters and strong correlations.
      const IdentificationAnalysis& analysis = part.analysis;
      for (Eigen::Index k = 0; k < analysis.std_dev.size(); ++k) {
        const double sd = analysis.std_dev[k];
        if (std::isfinite(sd) && sd > options.sd_tolerance &&
            k < static_cast<Eigen::Index>(analysis.parameter_names.size())) {
          verdict.weak.push_back({where, analysis.parameter_names[static_cast<size_t>(k)], sd});
        }
      }
      const Eigen::MatrixXd& c = fit.correlation;
      for (Eigen::Index a = 0; a < c.rows(); ++a) {
        for (Eigen::Index b = a + 1; b < c.cols(); ++b) {
          if (std::abs(c(a, b)) > options.correlation_limit &&
              b < static_cast<Eigen::Index>(fit.parameter_names.size())) {
            verdict.correlated.push_back({where, fit.parameter_names[static_cast<size_t>(a)],
                                          fit.parameter_names[static_cast<size_t>(b)], c(a, b)});
          }
        }
      }
      for (const PriorOutcome& prior : part.priors) {
        if (prior.pull > kPriorTension) verdict.tensions.push_back({where, prior});
      }
    }
  }
  const double tests = static_cast<double>(std::max<size_t>(verdict.noise.size(), 1));
  verdict.noise_level = options.false_alarm / (2.0 * tests);
  for (NoiseTest& test : verdict.noise) {
    test.too_large = test.p_upper < verdict.noise_level;
    test.too_small = test.p_lower < verdict.noise_level;
  }
  // Trends: each residual series of each sub-problem against each input.
  std::vector<TrendFinding> candidates;
  for (const StageReport& stage : result.stages) {
    for (const SubProblemReport& part : stage.parts) {
      const FitRecord& fit = part.fit;
      if (fit.parameters == 0 || !fit.inherited.empty()) continue;
      const bool normalise =
          options.noise_declared && fit.expected_variance.size() == fit.residuals.size();
      const int series_count = fit.SeriesCount();
      for (int s = 0; s < series_count; ++s) {
        // The series' residuals in residual order: one component of one run (a series is
        // one term's component), row by row.
        std::vector<Eigen::Index> members;
        std::vector<int> member_rows;
        for (const FitRecord::Run& run : fit.runs) {
          const int per_row = static_cast<int>(run.series.size());
          for (int c = 0; c < per_row; ++c) {
            if (run.series[static_cast<size_t>(c)] != s) continue;
            for (int i = run.begin + c; i < run.end; i += per_row) {
              const int row = (i - run.begin) / per_row;
              if (row >= static_cast<int>(data.rows.size())) continue;
              if (normalise && !(fit.expected_variance[i] > 0.0)) continue;
              members.push_back(i);
              member_rows.push_back(row);
            }
          }
        }
        if (members.size() < 4) continue;
        const Eigen::Index n = static_cast<Eigen::Index>(members.size());
        Eigen::VectorXd y(n);
        for (Eigen::Index m = 0; m < n; ++m) {
          const Eigen::Index i = members[static_cast<size_t>(m)];
          y[m] =
              normalise ? fit.residuals[i] / std::sqrt(fit.expected_variance[i]) : fit.residuals[i];
        }
        const Eigen::Index inputs = data.rows.front().inputs.size();
        for (Eigen::Index j = 0; j < inputs; ++j) {
          Eigen::VectorXd q(n);
          for (Eigen::Index m = 0; m < n; ++m) {
            q[m] = data.rows[static_cast<size_t>(member_rows[static_cast<size_t>(m)])].inputs[j];
          }
          const TrendTest test = TestTrend(y, q);
          if (!test.tested) continue;
          ++verdict.trend_tests;
          candidates.push_back(
              {{stage.name, part.label, part.limb}, static_cast<int>(j + 1), s, test});
        }
      }
    }
  }
  const double trend_level = options.false_alarm / std::max(verdict.trend_tests, 1);
  for (const TrendFinding& finding : candidates) {
    if (finding.test.p < trend_level) verdict.trends.push_back(finding);
  }
  std::stable_sort(
      verdict.trends.begin(), verdict.trends.end(),
      [](const TrendFinding& a, const TrendFinding& b) { return a.test.F > b.test.F; });
  return verdict;
}

namespace {

std::string Place(const FitPlace& where) {
  return where.limb > 0 ? fmt::format("stage '{}', limb {}", where.stage, where.limb)
                        : fmt::format("stage '{}', {}", where.stage, where.label);
}

}  // namespace

std::vector<std::string> VerdictLines(const FitVerdict& verdict) {
  std::vector<std::string> lines;
  const int percent = static_cast<int>(std::lround(verdict.options.false_alarm * 100.0));
  if (!verdict.options.noise_declared) {
    lines.push_back(verdict.options.noise_note.empty()
                        ? "verdict: no tracker noise declared (--sigma): the residuals' scale "
                          "is not tested"
                        : "verdict: " + verdict.options.noise_note);
  } else if (verdict.noise.empty()) {
    lines.push_back("verdict: no sub-problem has more residuals than parameters to test");
  } else {
    const auto worst =
        std::max_element(verdict.noise.begin(), verdict.noise.end(),
                         [](const NoiseTest& a, const NoiseTest& b) { return a.ratio < b.ratio; });
    const auto least =
        std::min_element(verdict.noise.begin(), verdict.noise.end(),
                         [](const NoiseTest& a, const NoiseTest& b) { return a.ratio < b.ratio; });
    if (worst->too_large) {
      lines.push_back(fmt::format(
          "verdict: the residuals are {:.3g}x the declared noise in {} (chi-squared {:.1f} on {} "
          "degrees of freedom): blunders or errors the model does not have",
          worst->ratio, Place(worst->where), worst->chi2, worst->dof));
      const auto others = std::count_if(verdict.noise.begin(), verdict.noise.end(),
                                        [](const NoiseTest& t) { return t.too_large; });
      if (others > 1) {
        lines.push_back(fmt::format("verdict: {} of the {} sub-problems exceed the declared noise",
                                    others, verdict.noise.size()));
      }
    } else if (least->too_small) {
      lines.push_back(fmt::format(
          "verdict: the residuals are {:.3g}x the declared noise in {}: the declared noise is "
          "larger than the data show",
          least->ratio, Place(least->where)));
    } else {
      lines.push_back(fmt::format(
          "verdict: the residuals are consistent with the declared noise ({} sub-problems, "
          "chi-squared, {}% false alarms in all; from {:.3g}x in {} to {:.3g}x in {})",
          verdict.noise.size(), percent, least->ratio, Place(least->where), worst->ratio,
          Place(worst->where)));
    }
  }
  if (!verdict.untested.empty()) {
    std::vector<std::string> stages;
    for (const UntestedPart& part : verdict.untested) {
      if (std::find(stages.begin(), stages.end(), part.where.stage) == stages.end()) {
        stages.push_back(part.where.stage);
      }
    }
    for (const std::string& stage : stages) {
      lines.push_back(fmt::format(
          "verdict: stage '{}' is not tested: its residuals rest on an earlier stage's "
          "estimates (e.g. {}), whose errors they carry",
          stage,
          verdict.untested.front().where.stage == stage
              ? verdict.untested.front().inherited.front()
              : std::find_if(verdict.untested.begin(), verdict.untested.end(),
                             [&](const UntestedPart& p) { return p.where.stage == stage; })
                    ->inherited.front()));
    }
  }
  if (verdict.trends.empty()) {
    lines.push_back(fmt::format(
        "model: no residual trend against the inputs beyond noise ({} tests, {}% false alarms "
        "in all)",
        verdict.trend_tests, percent));
  }
  std::vector<std::string> seen;
  for (const TrendFinding& finding : verdict.trends) {
    const std::string key = fmt::format("{}/{}", Place(finding.where), finding.input);
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
    seen.push_back(key);
    if (seen.size() > 5) {
      lines.push_back(fmt::format("model: ... and more residual trends (the report's fit.trends)"));
      break;
    }
    lines.push_back(fmt::format(
        "model: the residuals of {} follow q{} (F = {:.3g}, p = {:.2g}): an effect the model "
        "does not have (an actuator gain, a nonlinear input, a joint error)",
        Place(finding.where), finding.input, finding.test.F, finding.test.p));
  }
  for (size_t k = 0; k < verdict.weak.size(); ++k) {
    if (k == 5) {
      lines.push_back(fmt::format("weakly determined: ... {} in all (the report's fit.weak)",
                                  verdict.weak.size()));
      break;
    }
    const WeakParameter& weak = verdict.weak[k];
    lines.push_back(
        fmt::format("weakly determined: {}: {} has standard deviation {:.3g} (above "
                    "--sd-tolerance {:.3g})",
                    Place(weak.where), weak.name, weak.std_dev, verdict.options.sd_tolerance));
  }
  for (size_t k = 0; k < verdict.correlated.size(); ++k) {
    if (k == 5) {
      lines.push_back(fmt::format("correlated: ... {} pairs in all (the report's fit.correlated)",
                                  verdict.correlated.size()));
      break;
    }
    const StrongCorrelation& c = verdict.correlated[k];
    lines.push_back(
        fmt::format("correlated: {}: {} and {} ({:+.4f}): the data barely separate them",
                    Place(c.where), c.first, c.second, c.correlation));
  }
  for (const PriorTension& tension : verdict.tensions) {
    lines.push_back(fmt::format(
        "prior: {}: {} lies {:.3g} sigma from its prior's centre (sigma {:.3g}): the data pull "
        "hard against the prior",
        Place(tension.where), tension.prior.block, tension.prior.pull, tension.prior.sigma));
  }
  return lines;
}

}  // namespace pkmcal
