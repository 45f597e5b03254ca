#pragma once
// The calibration methods `pkmcal bench` compares (contract: interface.md, `bench --json`):
//   two-step         the mechanism's staged plan (the seed's decomposition);
//   two-step+refine  the plan with its joint refinement stage;
//   simultaneous     every closure residual of every measurement (the residuals of all
//                    stages, in 3-D) in ONE problem over ALL parameters, from the start
//                    geometry: the staging removed;
//   full-pose        the conventional error model: measured pose against forward kinematics
//                    over all parameters at once, with analytic Jacobians by implicit
//                    differentiation of the closure, dT/dtheta = -J_c_pose^-1 J_c_theta.
// All work for any mechanism that provides Parameters() and ClosureParameterJacobian().

#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/constraint.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/parameter_block.h"

namespace pkmcal {

/// The methods' names, in the order of the contract.
const std::vector<std::string>& CalibrationMethodNames();

struct MethodResult {
  std::string method;
  std::unique_ptr<Mechanism> identified;
  std::vector<SolverSummary> summaries;  ///< one per sub-problem solved, in order
  int iterations = 0, evaluations = 0;   ///< totals over all of them
  /// RMS of the residuals the method minimises at its end, over all sub-problems of its last
  /// stage (closure residuals in metres; for full-pose, pose residuals with rotations scaled
  /// by the platform radius to metres).
  double final_rms = 0.0;
  bool converged = false;
  std::string status;  ///< "converged", or the first failure (backend codes included)
};

/// Runs one method. Throws UsageError for an unknown method name, and what Calibrate throws.
MethodResult RunCalibrationMethod(const std::string& method, const Mechanism& start,
                                  std::shared_ptr<const MeasurementSet> data,
                                  const Optimizer& optimizer,
                                  const PlanRunOptions& run_options = {});

/// The residual of every closure equation of every measurement at its measured pose, as one
/// constraint over all blocks of `prototype.Parameters()` (6 residuals per row, metres).
class ClosureResiduals final : public Constraint {
 public:
  ClosureResiduals(const Mechanism& prototype, std::shared_ptr<const MeasurementSet> data);
  std::string Name() const override { return "closure-residuals"; }
  int NumResiduals() const override;
  std::vector<int> BlockSizes() const override;
  std::vector<std::string> BlockRoles() const override { return names_; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override;

 private:
  const Mechanism& prototype_;
  std::shared_ptr<const MeasurementSet> data_;
  std::unique_ptr<ParameterStore> layout_;  // scratch: the block values being evaluated
  std::vector<std::string> names_;
};

/// The pose error of forward kinematics at every measurement: 6 residuals per row,
/// [p_fk - p_measured; length_scale * Log(R_fk R_measured^T)] (metres), over all blocks of
/// `prototype.Parameters()`. Rows whose forward kinematics fails give NaN residuals (an
/// optimizer then rejects the step).
class FullPoseResiduals final : public Constraint {
 public:
  FullPoseResiduals(const Mechanism& prototype, std::shared_ptr<const MeasurementSet> data,
                    double length_scale);
  std::string Name() const override { return "full-pose-residuals"; }
  int NumResiduals() const override;
  std::vector<int> BlockSizes() const override;
  std::vector<std::string> BlockRoles() const override { return names_; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override;

 private:
  const Mechanism& prototype_;
  std::shared_ptr<const MeasurementSet> data_;
  double length_scale_;
  std::unique_ptr<ParameterStore> layout_;
  std::vector<std::string> names_;
  mutable std::vector<Pose> warm_starts_;  // each row's last pose: forward kinematics' start
};

}  // namespace pkmcal
