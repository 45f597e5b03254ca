#include "pkmcal/framework/fit_record.h"

#include <Eigen/Dense>
#include <algorithm>
#include <map>
#include <utility>
#include <vector>

namespace pkmcal {

int FitRecord::Row(Eigen::Index i) const {
  for (const Run& run : runs) {
    if (i >= run.begin && i < run.end) {
      return static_cast<int>((i - run.begin) / static_cast<Eigen::Index>(run.series.size()));
    }
  }
  return -1;
}

int FitRecord::Series(Eigen::Index i) const {
  for (const Run& run : runs) {
    if (i >= run.begin && i < run.end) {
      return run.series[static_cast<size_t>((i - run.begin) %
                                            static_cast<Eigen::Index>(run.series.size()))];
    }
  }
  return -1;
}

int FitRecord::SeriesCount() const {
  int count = 0;
  for (const Run& run : runs) {
    for (int s : run.series) count = std::max(count, s + 1);
  }
  return count;
}

FitRecord RecordFit(const LeastSquaresProblem& problem, int data_residuals, int data_rows,
                    bool per_residual) {
  FitRecord record;
  if (per_residual) {
    Eigen::VectorXd r;
    problem.Evaluate(&r, nullptr);
    if (r.size() == data_residuals) {
      record.residuals = std::move(r);  // no prior terms: kept as they are, not copied
    } else {
      record.residuals = r.head(data_residuals);
    }
    std::map<std::pair<int, int>, int> series;
    // One OriginOf per term (it names the constraint, a string per call).
    for (int start = 0; start < data_residuals;) {
      const LeastSquaresProblem::ResidualOrigin origin = problem.OriginOf(start);
      const int end = std::min(start + origin.term_residuals, data_residuals);
      if (data_rows > 0 && origin.term_residuals % data_rows == 0) {
        const int per_row = origin.term_residuals / data_rows;
        // The term's series, numbered in the order their first residuals come: one look-up
        // per series, not per residual. (A term cut short by `data_residuals` keeps its
        // first components' series.)
        FitRecord::Run run;
        run.begin = start;
        run.end = end;
        run.series.resize(static_cast<size_t>(per_row));
        for (size_t j = 0; j < run.series.size(); ++j) {
          const auto key = std::make_pair(origin.term, static_cast<int>(j));
          run.series[j] = j < static_cast<size_t>(end - start)
                              ? series.emplace(key, static_cast<int>(series.size())).first->second
                              : -1;
        }
        if (end > start && per_row > 0) record.runs.push_back(std::move(run));
      }
      start = std::max(end, start + 1);
    }
  }
  record.parameters = problem.TangentSize();
  record.parameter_names = problem.TangentNames();
  if (record.parameters > 0) {
    const Eigen::MatrixXd& normal = problem.NormalMatrixInPlace();
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
      const Eigen::MatrixXd covariance =
          ldlt.solve(Eigen::MatrixXd::Identity(record.parameters, record.parameters));
      const Eigen::VectorXd sd = covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
      if ((sd.array() > 0.0).all() && covariance.allFinite()) {
        record.correlation =
            sd.cwiseInverse().asDiagonal() * covariance * sd.cwiseInverse().asDiagonal();
      }
    }
  }
  return record;
}

}  // namespace pkmcal
