#pragma once
// Point on line: a point s fixed in the platform frame {T}, carried by a measured platform
// pose (R, p), lies on the line {c + t u} of {S} (u unit). Residual: the point's offset from
// the line, 3 components (metres; rank 2):
//   w = R s + p - c,   r = (I - u u^T) w
// Blocks s (3), c (3), u (3, unit). Jacobians:
//   J_r_s = (I - u u^T) R,  J_r_c = -(I - u u^T),  J_r_u = -(u.w) I - u w^T.

#include <vector>

#include "pkmcal/framework/constraint.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/pose_series.h"

namespace pkmcal {

class PointOnLine final : public Constraint, public RowRangeEvaluation {
 public:
  explicit PointOnLine(const Pose& platform_pose) : poses_(std::vector<Pose>{platform_pose}) {}
  /// Three residuals per measured pose.
  explicit PointOnLine(PoseSeries platform_poses) : poses_(std::move(platform_poses)) {}
  std::string Name() const override { return "point-on-line"; }
  int NumResiduals() const override { return 3 * static_cast<int>(poses_.size()); }
  int NumRows() const override { return static_cast<int>(poses_.size()); }
  void EvaluateRows(int begin, int end, const double* const* blocks, double* residuals,
                    double* const* jacobians) const override;
  std::vector<int> BlockSizes() const override { return {3, 3, 3}; }
  std::vector<std::string> BlockRoles() const override { return {"s", "c", "u"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override;

 private:
  PoseSeries poses_;
};

}  // namespace pkmcal
