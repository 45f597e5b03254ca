#include "pkmcal/framework/robust_calibration.h"

#include <fmt/format.h>

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <map>
#include <utility>

namespace pkmcal {
namespace {

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(middle), values.end());
  const double upper = values[middle];
  if (values.size() % 2 == 1) return upper;
  const double lower =
      *std::max_element(values.begin(), values.begin() + static_cast<long>(middle));
  return 0.5 * (lower + upper);
}

double ChiSquaredMedian(int k) {
  return boost::math::median(boost::math::chi_squared_distribution<double>(k));
}

std::shared_ptr<const MeasurementSet> Subset(const MeasurementSet& data,
                                             const std::vector<char>& rejected) {
  auto subset = std::make_shared<MeasurementSet>();
  subset->source = data.source;
  subset->form = data.form;
  for (size_t k = 0; k < data.rows.size(); ++k) {
    if (!rejected[k]) subset->rows.push_back(data.rows[k]);
  }
  return subset;
}

// Rows beyond the threshold anywhere in the plan, each at its largest normalised residual.
std::vector<RowOutlier> Screen(const std::vector<RowResiduals>& evaluation,
                               const MeasurementSet& data, const RobustOptions& robust) {
  std::vector<RowOutlier> worst(data.rows.size());
  std::vector<char> flagged(data.rows.size(), 0);
  for (const RowResiduals& part : evaluation) {
    if (part.block_size <= 0) continue;
    const double sigma = RobustSigma(part, robust.min_sigma);
    for (size_t k = 0; k < part.norms.size() && k < data.rows.size(); ++k) {
      const double z = part.norms[k] / sigma;
      const double deviate = EquivalentDeviate(z * z, part.block_size);
      if (deviate > robust.threshold && deviate > worst[k].normalised) {
        flagged[k] = 1;
        worst[k] = {static_cast<int>(k), data.rows[k].id, data.rows[k].line, part.stage, part.limb,
                    part.norms[k],       deviate};
      }
    }
  }
  std::vector<RowOutlier> outliers;
  for (size_t k = 0; k < data.rows.size(); ++k) {
    if (flagged[k]) outliers.push_back(worst[k]);
  }
  return outliers;
}

}  // namespace

std::vector<RowResiduals> EvaluatePlanRows(const CalibrationPlan& plan,
                                           const ParameterStore& parameters, int rows) {
  std::vector<RowResiduals> out;
  for (const int stage_index : plan.Order()) {
    const Stage& stage = plan.stages()[stage_index];
    std::vector<SubProblem> parts = stage.build(parameters);
    for (SubProblem& part : parts) {
      if (!part.problem) continue;
      RowResiduals entry;
      entry.stage = stage.name;
      entry.limb = part.limb;
      Eigen::VectorXd r;  // residuals only: the screening needs no Jacobian
      part.problem->Evaluate(&r, nullptr);
      const Eigen::VectorXd s = part.problem->RowSquaredNorms(r, rows);
      const std::vector<int> row_of = part.problem->ResidualRows(rows);
      entry.block_size = rows > 0 ? static_cast<int>(std::count_if(row_of.begin(), row_of.end(),
                                                                   [](int k) { return k >= 0; })) /
                                        rows
                                  : 0;
      for (Eigen::Index k = 0; k < s.size(); ++k) entry.norms.push_back(std::sqrt(s[k]));
      out.push_back(std::move(entry));
    }
  }
  return out;
}

double RobustSigma(const RowResiduals& rows, double min_sigma) {
  if (rows.block_size <= 0 || rows.norms.empty()) return min_sigma;
  std::vector<double> squared;
  squared.reserve(rows.norms.size());
  for (double n : rows.norms) squared.push_back(n * n);
  const double sigma = std::sqrt(Median(std::move(squared)) / ChiSquaredMedian(rows.block_size));
  return std::isfinite(sigma) ? std::max(sigma, min_sigma) : min_sigma;
}

double EquivalentDeviate(double squared, int k) {
  if (!(squared > 0.0)) return 0.0;
  if (k == 1) return std::sqrt(squared);
  if (!std::isfinite(squared)) return squared;
  const boost::math::chi_squared_distribution<double> chi(k);
  const double tail = boost::math::cdf(boost::math::complement(chi, squared));
  // Beyond double's reach the tail underflows; a deviate that large is a blunder whatever its
  // exact value: sqrt(squared) bounds it from above and stays monotonic.
  if (!(tail > 1e-300)) return std::sqrt(squared);
  if (tail >= 1.0) return 0.0;
  const boost::math::normal_distribution<double> normal;
  return std::max(0.0, boost::math::quantile(boost::math::complement(normal, 0.5 * tail)));
}

RobustCalibration CalibrateRobust(const Mechanism& start,
                                  std::shared_ptr<const MeasurementSet> data,
                                  const Optimizer& optimizer, const CalibrationOptions& options,
                                  const PlanRunOptions& run_options, const RobustOptions& robust) {
  const int rows = static_cast<int>(data->rows.size());
  PlanRunOptions plain = run_options;
  plain.loss = nullptr;
  plain.data = data;
  // 1. Plain least squares on every row.
  Calibration first = Calibrate(start, data, optimizer, options, plain);
  const std::unique_ptr<CalibrationPlan> all_rows = start.MakeCalibrationPlan(data, options);
  // 2. A redescending loss, each sub-problem at its own robust scale, from that estimate.
  std::map<std::pair<std::string, int>, std::shared_ptr<const RobustLoss>> losses;
  for (const RowResiduals& part : EvaluatePlanRows(*all_rows, *first.result.parameters, rows)) {
    if (part.block_size <= 0) continue;
    const double a = robust.cauchy_constant * RobustSigma(part, robust.min_sigma) *
                     std::sqrt(static_cast<double>(part.block_size));
    losses[{part.stage, part.limb}] = MakeRobustLoss("cauchy", a);
  }
  PlanRunOptions weighted = plain;
  weighted.loss = [losses](const std::string& stage,
                           int limb) -> std::shared_ptr<const RobustLoss> {
    const auto found = losses.find({stage, limb});
    return found == losses.end() ? nullptr : found->second;
  };
  std::unique_ptr<ParameterStore> current;
  try {
    Calibration m_estimate = Calibrate(*first.identified, data, optimizer, options, weighted);
    current = std::move(m_estimate.result.parameters);
  } catch (const ConvergenceError&) {
    current = CopyStore(*first.result.parameters);  // screen from the plain estimate instead
  }
  // 3-4. Screen every row, refit on the rest, until the rejected rows are those left out.
  RobustCalibration out;
  std::vector<char> left_out(data->rows.size(), 0);
  bool have_fit = false;
  for (int pass = 0; pass <= robust.max_passes; ++pass) {
    std::vector<RowOutlier> outliers =
        Screen(EvaluatePlanRows(*all_rows, *current, rows), *data, robust);
    std::vector<char> rejected(data->rows.size(), 0);
    for (const RowOutlier& o : outliers) rejected[static_cast<size_t>(o.row)] = 1;
    if (have_fit && rejected == left_out) {
      out.outliers = std::move(outliers);
      out.fixed_point = true;
      return out;
    }
    if (pass == robust.max_passes) break;
    left_out = rejected;
    if (std::find(left_out.begin(), left_out.end(), 1) == left_out.end()) {
      out.calibration = std::move(first);  // all rows kept: the plain fit is that refit
      first = {};
      if (!out.calibration.result.parameters) {  // used once already
        out.calibration = Calibrate(start, data, optimizer, options, plain);
      }
      out.rows_used = rows;
    } else {
      const std::shared_ptr<const MeasurementSet> kept = Subset(*data, left_out);
      PlanRunOptions refit = plain;
      refit.data = kept;
      try {
        out.calibration = Calibrate(start, kept, optimizer, options, refit);
      } catch (const DegenerateDataError& e) {
        throw DegenerateDataError(fmt::format("--robust left {} of {} rows out as blunders: {}",
                                              outliers.size(), rows, e.what()));
      }
      out.rows_used = static_cast<int>(kept->rows.size());
    }
    out.outliers = std::move(outliers);
    ++out.refits;
    have_fit = true;
    current = CopyStore(*out.calibration.result.parameters);
  }
  out.fixed_point = false;
  return out;
}

std::vector<RowOutlier> LowWeightRows(const CalibrationResult& result, const MeasurementSet& data,
                                      double below) {
  std::vector<RowOutlier> lowest(data.rows.size());
  std::vector<char> flagged(data.rows.size(), 0);
  for (const StageReport& stage : result.stages) {
    for (const SubProblemReport& part : stage.parts) {
      for (size_t k = 0; k < part.row_weights.size() && k < data.rows.size(); ++k) {
        const double w = part.row_weights[k];
        if (w < below && (!flagged[k] || w < lowest[k].normalised)) {
          flagged[k] = 1;
          lowest[k] = {static_cast<int>(k),
                       data.rows[k].id,
                       data.rows[k].line,
                       stage.name,
                       part.limb,
                       part.row_residual_norms[k],
                       w};
        }
      }
    }
  }
  std::vector<RowOutlier> outliers;
  for (size_t k = 0; k < data.rows.size(); ++k) {
    if (flagged[k]) outliers.push_back(lowest[k]);
  }
  return outliers;
}

}  // namespace pkmcal
