#pragma once
// Writing Jacobian blocks into the row-major arrays Constraint::Evaluate fills (constraint.h).

#include <Eigen/Core>
#include <vector>

#include "pkmcal/framework/actuated_constraint.h"

namespace pkmcal {

/// A 1x3 row at `out`.
inline void Put(double* out, const Eigen::RowVector3d& row) {
  Eigen::Map<Eigen::RowVector3d> target(out);
  target = row;
}

/// A 3x3 block at `out`, row-major.
inline void PutMatrix(double* out, const Eigen::Matrix3d& matrix) {
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> target(out);
  target = matrix;
}

/// ActuatedConstraint::Evaluate's handling of the gain block, for rows [begin, end) of a
/// constraint with one residual per input and `own` geometry blocks
/// (RowRangeEvaluation::EvaluateRows): `rows(gain, d_scaled_input)` evaluates the range at the
/// scaled inputs, then d r / d g = (d r / d(g q)) q.
template <class ScaledRows>
void ActuatedRows(const ActuatedConstraint& constraint, int own, int begin, int end,
                  const double* const* blocks, double* const* jacobians, const ScaledRows& rows) {
  if (!constraint.with_gain()) {
    rows(1.0, nullptr);
    return;
  }
  double* const d_gain = jacobians ? jacobians[own] : nullptr;
  rows(blocks[own][0], d_gain);
  if (!d_gain) return;
  const std::vector<double>& inputs = constraint.inputs();
  for (int k = begin; k < end; ++k) d_gain[k - begin] *= inputs[static_cast<size_t>(k)];
}

}  // namespace pkmcal
