#pragma once
// A constraint whose residuals depend on one actuator input per measurement, and which can
// take that actuator's gain g as a block (the contract's per-limb "gain"): the mechanism moves
// g q where its closure uses q. A derived constraint writes its residuals at the scaled inputs
// g q_k and their derivatives with respect to the scaled input; the framework adds the gain's
// block and its Jacobian by the chain rule
//   d r_k / d g = (d r_k / d(g q)) q_k.
// Built without the gain block the constraint reads exactly the blocks it declares and
// evaluates at q_k (g = 1). Plans choose between the two with TakeActuatorInput
// (actuator_gains.h): a gain the stage identifies is a block, a known gain is folded into the
// inputs.

#include <string>
#include <vector>

#include "pkmcal/framework/constraint.h"

namespace pkmcal {

class ActuatedConstraint : public Constraint {
 public:
  /// `inputs`: each measurement's actuator input (m or rad). `with_gain`: the constraint
  /// reads one block more, after its own: the actuator's gain (1 element, dimensionless).
  ActuatedConstraint(std::vector<double> inputs, bool with_gain)
      : inputs_(std::move(inputs)), with_gain_(with_gain) {}

  /// The derived constraint's own blocks, then the gain block (role "gain") when it has one.
  std::vector<int> BlockSizes() const final;
  std::vector<std::string> BlockRoles() const final;
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const final;

  const std::vector<double>& inputs() const { return inputs_; }
  bool with_gain() const { return with_gain_; }

 protected:
  virtual std::vector<int> GeometryBlockSizes() const = 0;
  virtual std::vector<std::string> GeometryBlockRoles() const = 0;
  /// The residuals at inputs gain * inputs()[k], the Jacobians of the own blocks (the array
  /// has one entry per own block, each possibly null), and when `d_scaled_input` is not null
  /// d r / d(g q) of every residual (NumResiduals values). Residuals are grouped by
  /// measurement: NumResiduals() / inputs().size() consecutive residuals per input.
  virtual void EvaluateScaled(const double* const* blocks, double gain, double* residuals,
                              double* const* jacobians, double* d_scaled_input) const = 0;

 private:
  std::vector<double> inputs_;
  bool with_gain_;
};

}  // namespace pkmcal
