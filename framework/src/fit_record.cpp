#include "pkmcal/framework/fit_record.h"

#include <Eigen/Dense>
#include <algorithm>
#include <map>
#include <utility>
#include <vector>

namespace pkmcal {

FitRecord RecordFit(const LeastSquaresProblem& problem, int data_residuals, int data_rows) {
  FitRecord record;
  Eigen::VectorXd r;
  problem.Evaluate(&r, nullptr);
  if (r.size() == data_residuals) {
    record.residuals = std::move(r);  // no prior terms: kept as they are, not copied
  } else {
    record.residuals = r.head(data_residuals);
  }
  record.row.assign(static_cast<size_t>(data_residuals), -1);
  record.series.assign(static_cast<size_t>(data_residuals), -1);
  std::map<std::pair<int, int>, int> series;
  // One OriginOf per term (it names the constraint, a string per call).
  for (int start = 0; start < data_residuals;) {
    const LeastSquaresProblem::ResidualOrigin origin = problem.OriginOf(start);
    const int end = std::min(start + origin.term_residuals, data_residuals);
    if (data_rows > 0 && origin.term_residuals % data_rows == 0) {
      const int per_row = origin.term_residuals / data_rows;
      // The term's series, numbered in the order their first residuals come: one look-up
      // per series, not per residual.
      std::vector<int> number(static_cast<size_t>(std::min(per_row, end - start)));
      for (size_t j = 0; j < number.size(); ++j) {
        const auto key = std::make_pair(origin.term, static_cast<int>(j));
        number[j] = series.emplace(key, static_cast<int>(series.size())).first->second;
      }
      for (int i = start; i < end; ++i) {
        record.row[i] = (i - start) / per_row;
        record.series[i] = number[static_cast<size_t>((i - start) % per_row)];
      }
    }
    start = std::max(end, start + 1);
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
