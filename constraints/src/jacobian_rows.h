#pragma once
// Writing Jacobian blocks into the row-major arrays Constraint::Evaluate fills (constraint.h).

#include <Eigen/Core>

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

}  // namespace pkmcal
