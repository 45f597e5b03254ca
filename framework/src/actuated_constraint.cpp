#include "pkmcal/framework/actuated_constraint.h"

namespace pkmcal {

std::vector<int> ActuatedConstraint::BlockSizes() const {
  std::vector<int> sizes = GeometryBlockSizes();
  if (with_gain_) sizes.push_back(1);
  return sizes;
}

std::vector<std::string> ActuatedConstraint::BlockRoles() const {
  std::vector<std::string> roles = GeometryBlockRoles();
  if (with_gain_) roles.push_back("gain");
  return roles;
}

void ActuatedConstraint::Evaluate(const double* const* blocks, double* residuals,
                                  double* const* jacobians) const {
  if (!with_gain_) {
    EvaluateScaled(blocks, 1.0, residuals, jacobians, nullptr);
    return;
  }
  const std::size_t own = GeometryBlockSizes().size();
  const double gain = blocks[own][0];
  double* const d_gain = jacobians ? jacobians[own] : nullptr;
  // d r / d(g q) goes straight into the gain's Jacobian column, then times q.
  EvaluateScaled(blocks, gain, residuals, jacobians, d_gain);
  if (!d_gain || inputs_.empty()) return;
  const int per_input = NumResiduals() / static_cast<int>(inputs_.size());
  for (int i = 0; i < NumResiduals(); ++i) d_gain[i] *= inputs_[i / per_input];
}

}  // namespace pkmcal
