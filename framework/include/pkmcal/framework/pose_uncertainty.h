#pragma once
// The predicted pose error of a calibrated machine: the covariance of its identified
// parameters (parameter_covariance.h) pushed through forward kinematics at given inputs
// (docs/uncertainty.md). `predict` prints it; a predicted-error map can draw it.

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <vector>

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/parameter_covariance.h"

namespace pkmcal {

struct PoseSigma {
  bool converged = false;        ///< forward kinematics of the calibrated machine converged
  double position_m = 0.0;       ///< sqrt(trace of the 3x3 position covariance)
  double orientation_rad = 0.0;  ///< sqrt(trace of the 3x3 rotation-vector covariance)
};

/// The blocks of `mechanism`'s calibration plan (its whole plan, with gains when `gains`) at
/// the mechanism's own geometry: the parameters a report's covariance names. Throws Error if
/// the mechanism has no plan.
std::unique_ptr<ParameterStore> PlanBlocksOf(const Mechanism& mechanism, bool gains);

/// Throws Error naming the first parameter of `covariance` ("limb1.n[2]") that is not a
/// tangent coordinate of `blocks`.
void CheckCovarianceNames(const ParameterCovariance& covariance, const ParameterStore& blocks);

/// Per input vector, the standard pose error of forward kinematics of
/// `calibrated` = WithParameters(blocks) due to the parameters' covariance: with D = dT/dtheta
/// (central differences over the tangent coordinates of `blocks` the covariance names, each
/// perturbed machine solved from the calibrated machine's pose), Cov(T) = D C D^T.
/// `progress` (optional) is told (done, total) after each parameter's solves (a long run on
/// many rows: `predict` shows it on a terminal).
using PredictProgress = std::function<void(int done, int total)>;
std::vector<PoseSigma> PredictPoseSigmas(const Mechanism& calibrated, const ParameterStore& blocks,
                                         const ParameterCovariance& covariance,
                                         const std::vector<Eigen::VectorXd>& inputs,
                                         const PredictProgress& progress = {});

/// The same with the blocks found by PlanBlocksOf (with gains if plain blocks do not hold
/// every name); throws Error when the names do not match the mechanism.
std::vector<PoseSigma> PredictPoseSigmas(const Mechanism& calibrated,
                                         const ParameterCovariance& covariance,
                                         const std::vector<Eigen::VectorXd>& inputs,
                                         const PredictProgress& progress = {});

}  // namespace pkmcal
