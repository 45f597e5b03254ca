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
//
// Both are ActuatedConstraints: built `with_gain`, they read a last block g (the actuator's
// gain) and use g q for q; d r / d(g q) is -qhat.e / |e| (sliding) and -1 (growing).

#include <vector>

#include "pkmcal/framework/actuated_constraint.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/pose_series.h"

namespace pkmcal {

class PointOnSlidingSphere final : public ActuatedConstraint, public RowRangeEvaluation {
 public:
  PointOnSlidingSphere(const Pose& platform_pose, double input)
      : ActuatedConstraint({input}, false), poses_(std::vector<Pose>{platform_pose}) {}
  /// One residual per measurement: pose k with input k; `with_gain`: a last block, the gain.
  PointOnSlidingSphere(PoseSeries platform_poses, std::vector<double> inputs,
                       bool with_gain = false);
  std::string Name() const override { return "point-on-sliding-sphere"; }
  int NumResiduals() const override { return static_cast<int>(poses_.size()); }
  int NumRows() const override { return static_cast<int>(poses_.size()); }
  void EvaluateRows(int begin, int end, const double* const* blocks, double* residuals,
                    double* const* jacobians) const override;

 protected:
  std::vector<int> GeometryBlockSizes() const override { return {3, 3, 3, 1}; }
  std::vector<std::string> GeometryBlockRoles() const override { return {"s", "Q", "qhat", "l"}; }
  void EvaluateScaled(const double* const* blocks, double gain, double* residuals,
                      double* const* jacobians, double* d_scaled_input) const override;

 private:
  void ScaledRows(int begin, int end, const double* const* blocks, double gain, double* residuals,
                  double* const* jacobians, double* d_scaled_input) const;
  PoseSeries poses_;
};

class PointOnGrowingSphere final : public ActuatedConstraint, public RowRangeEvaluation {
 public:
  PointOnGrowingSphere(const Pose& platform_pose, double input)
      : ActuatedConstraint({input}, false), poses_(std::vector<Pose>{platform_pose}) {}
  /// One residual per measurement: pose k with input k; `with_gain`: a last block, the gain.
  PointOnGrowingSphere(PoseSeries platform_poses, std::vector<double> inputs,
                       bool with_gain = false);
  std::string Name() const override { return "point-on-growing-sphere"; }
  int NumResiduals() const override { return static_cast<int>(poses_.size()); }
  int NumRows() const override { return static_cast<int>(poses_.size()); }
  void EvaluateRows(int begin, int end, const double* const* blocks, double* residuals,
                    double* const* jacobians) const override;

 protected:
  std::vector<int> GeometryBlockSizes() const override { return {3, 3, 1}; }
  std::vector<std::string> GeometryBlockRoles() const override { return {"s", "A", "L"}; }
  void EvaluateScaled(const double* const* blocks, double gain, double* residuals,
                      double* const* jacobians, double* d_scaled_input) const override;

 private:
  void ScaledRows(int begin, int end, const double* const* blocks, double gain, double* residuals,
                  double* const* jacobians, double* d_scaled_input) const;
  PoseSeries poses_;
};

}  // namespace pkmcal
