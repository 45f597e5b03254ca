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

}  // namespace pkmcal
