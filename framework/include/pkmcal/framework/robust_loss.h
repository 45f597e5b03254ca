#pragma once
// Robust losses (after Ceres' LossFunction): a function rho of the squared norm s = |r_b|^2 of
// one residual block, so a least-squares problem minimises 1/2 sum_b rho(|r_b|^2) instead of
// 1/2 sum_b |r_b|^2. Every loss has rho(s) ~ s near 0 (rho(0) = 0, rho'(0) = 1), a scale a (in
// the residuals' units, metres) and Ceres' name and formula with b = a^2:
//
//   huber    rho = s                          for s <= b,  2 a sqrt(s) - b          beyond
//   soft_l1  rho = 2 b (sqrt(1 + s / b) - 1)
//   cauchy   rho = b log(1 + s / b)
//   tukey    rho = b / 3 (1 - (1 - s / b)^3)  for s <= b,  b / 3                    beyond
//
// rho'(s) is the weight iteratively reweighted least squares gives the block (the gradient of
// 1/2 rho(|r|^2) is rho'(s) J^T r): huber a / |r| beyond a, cauchy 1 / (1 + s / b), tukey
// (1 - s / b)^2 inside a and 0 beyond (redescending: a gross error has no influence at all).

#include <memory>
#include <string>
#include <vector>

namespace pkmcal {

class RobustLoss {
 public:
  virtual ~RobustLoss() = default;
  /// Ceres' name: "huber", "soft_l1", "cauchy", "tukey".
  virtual std::string Name() const = 0;
  /// rho(s), rho'(s), rho''(s) at s >= 0 (Ceres' LossFunction::Evaluate).
  virtual void Evaluate(double s, double rho[3]) const = 0;
  /// The scale a (m or rad).
  double scale() const { return scale_; }
  /// rho(s) alone.
  double Rho(double s) const;
  /// rho'(s): the block's IRLS weight, in [0, 1].
  double Weight(double s) const;

 protected:
  explicit RobustLoss(double scale) : scale_(scale) {}

 private:
  double scale_;
};

/// The names MakeRobustLoss accepts, in the order the messages list them.
std::vector<std::string> RobustLossNames();

/// The loss `name` with scale `scale`. Throws UsageError listing the valid names for an
/// unknown name, and UsageError for a scale that is not finite and > 0.
std::shared_ptr<const RobustLoss> MakeRobustLoss(const std::string& name, double scale);

}  // namespace pkmcal
