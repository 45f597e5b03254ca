#pragma once
// Point on plane: a point s fixed in the platform frame {T}, carried by a measured platform
// pose (R, p), lies on the plane {x : n.x = d} of {S}. Residual (the seed's Eq. 8, metres):
//   r = n.(R s + p) - d
// Blocks: n (unit normal, 3), d (offset, 1), s (point in {T}, 3). Jacobians (Eq. 10):
//   J_r_n = (R s + p)^T,  J_r_d = -1,  J_r_s = n^T R.

#include <vector>

#include "pkmcal/framework/constraint.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/pose_series.h"

namespace pkmcal {

/// One residual per measured pose (a batch of measurements is one constraint, so a problem
/// evaluates it in one call).
class PointOnPlane final : public Constraint, public RowRangeEvaluation {
 public:
  explicit PointOnPlane(const Pose& platform_pose) : poses_(std::vector<Pose>{platform_pose}) {}
  explicit PointOnPlane(PoseSeries platform_poses) : poses_(std::move(platform_poses)) {}
  std::string Name() const override { return "point-on-plane"; }
  int NumResiduals() const override { return static_cast<int>(poses_.size()); }
  int NumRows() const override { return static_cast<int>(poses_.size()); }
  void EvaluateRows(int begin, int end, const double* const* blocks, double* residuals,
                    double* const* jacobians) const override;
  std::vector<int> BlockSizes() const override { return {3, 1, 3}; }
  std::vector<std::string> BlockRoles() const override { return {"n", "d", "s"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override;

 private:
  PoseSeries poses_;
};

}  // namespace pkmcal
