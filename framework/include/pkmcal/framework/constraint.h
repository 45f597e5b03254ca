#pragma once
// A geometric constraint as a residual with analytic Jacobians (after Ceres' CostFunction):
// it reads parameter blocks in their ambient coordinates and writes residuals and, on request,
// the Jacobian of the residuals with respect to each block (row-major, residuals x block
// ambient size). A null Jacobian pointer means that block's Jacobian is not wanted. The data of
// one measurement (a pose, an input) lives in the constraint object.
//
// Every constraint is checked against central finite differences by
// tests/constraints/constraint_conformance_test.cpp.

#include <string>
#include <vector>

namespace pkmcal {

class Constraint {
 public:
  virtual ~Constraint() = default;
  virtual std::string Name() const = 0;
  virtual int NumResiduals() const = 0;
  /// Ambient sizes of the blocks the constraint reads, in order.
  virtual std::vector<int> BlockSizes() const = 0;
  /// Names of the roles of the blocks, in order ("n", "d", "s"), for messages.
  virtual std::vector<std::string> BlockRoles() const = 0;
  virtual void Evaluate(const double* const* blocks, double* residuals,
                        double* const* jacobians) const = 0;
};

/// Optional, beside Constraint (a constraint class derives from both): a constraint whose
/// residuals stack row by row (row k's residuals consecutive, the same number for every row)
/// and that can evaluate any range of its rows. LeastSquaresProblem then accumulates the
/// normal equations a block of rows at a time and never holds the Jacobian of all rows
/// (NormalEquationsInPlace). A class of its own, so that Constraint's interface, and with it
/// every plugin's, is unchanged; a constraint without it is evaluated whole.
class RowRangeEvaluation {
 public:
  virtual ~RowRangeEvaluation() = default;
  /// The number of rows: the constraint's NumResiduals() is a multiple of it.
  virtual int NumRows() const = 0;
  /// Evaluate's residuals and Jacobians of rows [begin, end) only (0 <= begin <= end <=
  /// NumRows()), written from the start of `residuals` and of each Jacobian (row-major, the
  /// range's residuals x the block's ambient size); exactly Evaluate's values for those rows.
  virtual void EvaluateRows(int begin, int end, const double* const* blocks, double* residuals,
                            double* const* jacobians) const = 0;
};

}  // namespace pkmcal
