#pragma once
// Constraints of limbs whose platform joint keeps a distance from a centre that swings on a
// circle (an R-S-S or parallelogram-R limb: the crank of a Clavel delta), and of a platform
// that never turns.
//
// PointOnSwingingSphere -- a point s fixed in {T}, carried by a measured pose (R, p), keeps
// the distance l from the crank tip A + Rot(n, q) c (right-handed rotation by the input q,
// radians, about the unit axis n; c perpendicular to n):
//   M(q) = cos q I + sin q [n]x + (1 - cos q) n n^T,   e = R s + p - A - M(q) c,   r = |e| - l
//   blocks s (3), A (3), n (3, unit), c (3), l (1); with u = e / |e|:
//   J_r_s = u^T R,  J_r_A = -u^T,  J_r_c = -u^T M(q),  J_r_l = -1,
//   J_r_n = -u^T (sin q (-[c]x) + (1 - cos q) (n c^T + (n.c) I)),
//   d r / d q = -u^T (-sin q c + cos q (n x c) + sin q (n.c) n).
// An ActuatedConstraint: built `with_gain` it reads the actuator's gain g last and uses g q.
//
// CrankPerpendicular -- one residual c.n (metres): the crank vector's component along its
// axis, which the sphere residuals cannot see (it moves the tip by a constant along the axis,
// the same as moving A), pinned at 0. Blocks c (3), n (3); J_c = n^T, J_n = c^T.
//
// ConstantOrientation -- a rotation R0 that every measured orientation R_j should equal:
// nine residuals per measurement, the entries of R0 - R_j column by column (the chordal
// distance; its least-squares solution is the chordal mean of the R_j). Block R0 (9 ambient,
// RotationManifold); Jacobian the 9 x 9 identity per measurement.
#include <string>
#include <vector>

#include "pkmcal/framework/actuated_constraint.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/pose_series.h"

namespace pkmcal {

class PointOnSwingingSphere final : public ActuatedConstraint {
 public:
  PointOnSwingingSphere(PoseSeries platform_poses, std::vector<double> inputs,
                        bool with_gain = false);
  std::string Name() const override { return "point-on-swinging-sphere"; }
  int NumResiduals() const override { return static_cast<int>(poses_.size()); }

 protected:
  std::vector<int> GeometryBlockSizes() const override { return {3, 3, 3, 3, 1}; }
  std::vector<std::string> GeometryBlockRoles() const override { return {"s", "A", "n", "c", "l"}; }
  void EvaluateScaled(const double* const* blocks, double gain, double* residuals,
                      double* const* jacobians, double* d_scaled_input) const override;

 private:
  PoseSeries poses_;
};

class CrankPerpendicular final : public Constraint {
 public:
  std::string Name() const override { return "crank-perpendicular"; }
  int NumResiduals() const override { return 1; }
  std::vector<int> BlockSizes() const override { return {3, 3}; }
  std::vector<std::string> BlockRoles() const override { return {"c", "n"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override;
};

class ConstantOrientation final : public Constraint {
 public:
  explicit ConstantOrientation(std::vector<Eigen::Matrix3d> rotations)
      : rotations_(std::move(rotations)) {}
  std::string Name() const override { return "constant-orientation"; }
  int NumResiduals() const override { return 9 * static_cast<int>(rotations_.size()); }
  std::vector<int> BlockSizes() const override { return {9}; }
  std::vector<std::string> BlockRoles() const override { return {"R0"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override;

 private:
  std::vector<Eigen::Matrix3d> rotations_;
};

}  // namespace pkmcal
