#pragma once
// Planar points on circles: the step-2 linkages of plane-limb mechanisms, in the limb plane's
// own 2-D frame (metres).
//
// PlanarPointOnSlidingCircle -- the seed's step 2 in the limb plane's frame {O_i} (Eqs. 12-14):
// a planar P-R linkage. The measured joint point r_S (2-D, metres) keeps the link length l from
// the revolute point, which slides from r_Q along the direction at angle phi with the input q:
//   e = r_Q + q [cos phi, sin phi] - r_S,   r = |e| - l                         (Eq. 13)
// Blocks r_Q (2), phi (1, radians), l (1). Jacobians (Eq. 14, its first block divided by |e|):
//   J_r_rQ = e^T / |e|,  J_r_phi = q e^T [-sin phi, cos phi] / |e|,  J_r_l = -1.
//
// PlanarPointOnGrowingCircle -- a planar R-P leg (the 3-RPS's step 2): the measured joint
// point r_S (2-D) lies on the circle about the revolute point r_A whose radius grows with the
// input q (the planar form of PointOnGrowingSphere):
//   e = r_S - r_A,   r = |e| - (L + q)
// Blocks r_A (2), L (1). Jacobians: J_r_rA = -e^T / |e|,  J_r_L = -1.
//
// Both are ActuatedConstraints: built `with_gain`, they read a last block g (the actuator's
// gain) and use g q for q; d r / d(g q) is e.[cos phi, sin phi] / |e| (sliding) and -1
// (growing).

#include <Eigen/Core>
#include <vector>

#include "pkmcal/framework/actuated_constraint.h"

namespace pkmcal {

class PlanarPointOnSlidingCircle final : public ActuatedConstraint, public RowRangeEvaluation {
 public:
  PlanarPointOnSlidingCircle(const Eigen::Vector2d& point, double input)
      : ActuatedConstraint({input}, false), points_{point} {}
  /// One residual per measurement: point k with input k; `with_gain`: a last block, the gain.
  PlanarPointOnSlidingCircle(std::vector<Eigen::Vector2d> points, std::vector<double> inputs,
                             bool with_gain = false);
  std::string Name() const override { return "planar-point-on-sliding-circle"; }
  int NumResiduals() const override { return static_cast<int>(points_.size()); }
  int NumRows() const override { return static_cast<int>(points_.size()); }
  void EvaluateRows(int begin, int end, const double* const* blocks, double* residuals,
                    double* const* jacobians) const override;

 protected:
  std::vector<int> GeometryBlockSizes() const override { return {2, 1, 1}; }
  std::vector<std::string> GeometryBlockRoles() const override { return {"r_Q", "phi", "l"}; }
  void EvaluateScaled(const double* const* blocks, double gain, double* residuals,
                      double* const* jacobians, double* d_scaled_input) const override;

 private:
  void ScaledRows(int begin, int end, const double* const* blocks, double gain, double* residuals,
                  double* const* jacobians, double* d_scaled_input) const;
  std::vector<Eigen::Vector2d> points_;
};

class PlanarPointOnGrowingCircle final : public ActuatedConstraint, public RowRangeEvaluation {
 public:
  PlanarPointOnGrowingCircle(const Eigen::Vector2d& point, double input)
      : ActuatedConstraint({input}, false), points_{point} {}
  /// One residual per measurement: point k with input k; `with_gain`: a last block, the gain.
  PlanarPointOnGrowingCircle(std::vector<Eigen::Vector2d> points, std::vector<double> inputs,
                             bool with_gain = false);
  std::string Name() const override { return "planar-point-on-growing-circle"; }
  int NumResiduals() const override { return static_cast<int>(points_.size()); }
  int NumRows() const override { return static_cast<int>(points_.size()); }
  void EvaluateRows(int begin, int end, const double* const* blocks, double* residuals,
                    double* const* jacobians) const override;

 protected:
  std::vector<int> GeometryBlockSizes() const override { return {2, 1}; }
  std::vector<std::string> GeometryBlockRoles() const override { return {"r_A", "L"}; }
  void EvaluateScaled(const double* const* blocks, double gain, double* residuals,
                      double* const* jacobians, double* d_scaled_input) const override;

 private:
  void ScaledRows(int begin, int end, const double* const* blocks, double gain, double* residuals,
                  double* const* jacobians, double* d_scaled_input) const;
  std::vector<Eigen::Vector2d> points_;
};

}  // namespace pkmcal
