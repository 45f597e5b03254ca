#pragma once
// Point on sphere: a point s fixed in the platform frame {T}, carried by a measured platform
// pose (R, p), keeps a distance from a centre. Two ways the sphere moves with an actuator
// input q (metres):
//
// PointOnSlidingSphere -- the centre slides along a line: the link of a P-R-S limb (the
// seed's step 2 in 3-D, the link-length closure of the 3-PRS):
//   e = R s + p - (Q + q qhat),   r = |e| - l
//   blocks s (3), Q (3), qhat (3, unit), l (1);
//   J_r_s = e^T R / |e|,  J_r_Q = -e^T / |e|,  J_r_qhat = -q e^T / |e|,  J_r_l = -1.
//
// PointOnGrowingSphere -- the radius grows with the input: a prismatic leg (3-RPS, 6-UPS):
//   e = R s + p - A,   r = |e| - (L + q)
//   blocks s (3), A (3), L (1);  J_r_s = e^T R / |e|,  J_r_A = -e^T / |e|,  J_r_L = -1.

#include <vector>

#include "pkmcal/framework/constraint.h"
#include "pkmcal/framework/pose.h"

namespace pkmcal {

class PointOnSlidingSphere final : public Constraint {
 public:
  PointOnSlidingSphere(const Pose& platform_pose, double input)
      : poses_{platform_pose}, inputs_{input} {}
  /// One residual per measurement: pose k with input k.
  PointOnSlidingSphere(std::vector<Pose> platform_poses, std::vector<double> inputs);
  std::string Name() const override { return "point-on-sliding-sphere"; }
  int NumResiduals() const override { return static_cast<int>(poses_.size()); }
  std::vector<int> BlockSizes() const override { return {3, 3, 3, 1}; }
  std::vector<std::string> BlockRoles() const override { return {"s", "Q", "qhat", "l"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override;

 private:
  std::vector<Pose> poses_;
  std::vector<double> inputs_;
};

class PointOnGrowingSphere final : public Constraint {
 public:
  PointOnGrowingSphere(const Pose& platform_pose, double input)
      : poses_{platform_pose}, inputs_{input} {}
  /// One residual per measurement: pose k with input k.
  PointOnGrowingSphere(std::vector<Pose> platform_poses, std::vector<double> inputs);
  std::string Name() const override { return "point-on-growing-sphere"; }
  int NumResiduals() const override { return static_cast<int>(poses_.size()); }
  std::vector<int> BlockSizes() const override { return {3, 3, 1}; }
  std::vector<std::string> BlockRoles() const override { return {"s", "A", "L"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override;

 private:
  std::vector<Pose> poses_;
  std::vector<double> inputs_;
};

}  // namespace pkmcal
