#pragma once
// The residual scale a sub-problem should show if the tracker's noise is what the user says.
// The stage residuals are geometric (distances to planes, spheres, circles) computed from the
// measured poses, so the noise of each residual is the pose noise propagated through it:
// var(r_i) = D_i^T Sigma_row D_i, with Sigma_row the 6x6 covariance of the row's measured pose
// (RetractPose's tangent [dp; dtheta]) and D_i the derivative of residual i with respect to
// that pose, taken by central differences of the mechanism's own plan rebuilt on perturbed
// poses (so it holds for any mechanism and any constraint). Correlations between the
// residuals of one row are not kept: each residual is normalised by its own variance.

#include <Eigen/Core>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"

namespace pkmcal {

/// The tracker noise a user declares (`calibrate --sigma S [--sigma-rad A]`).
struct TrackerNoise {
  /// m: the standard deviation of each reflector coordinate (points form), or of each
  /// measured position coordinate (pose form).
  double sigma = 0.0;
  /// rad: the standard deviation of the measured orientation about each axis (pose form;
  /// points form derives the orientation noise from the reflectors).
  double sigma_rad = 0.0;
};

using PoseCovariance = Eigen::Matrix<double, 6, 6>;

/// The covariance of `row`'s measured pose in RetractPose's tangent: diag(sigma^2 I,
/// sigma_rad^2 I) in pose form; in points form J sigma^2 J^T with J the derivative of the
/// pose of Eqs. (22)-(23) with respect to the 18 reflector coordinates (central differences).
PoseCovariance MeasuredPoseCovariance(const Measurement& row, MeasurementForm form,
                                      const TrackerNoise& noise);

/// Fills `fit.expected_variance` of every sub-problem in `result` (a run of `start`'s plan on
/// `data` with `options`), evaluating the residual derivatives at result.parameters.
void ExpectResidualVariances(const Mechanism& start, const MeasurementSet& data,
                             const CalibrationOptions& options, const TrackerNoise& noise,
                             CalibrationResult& result);

}  // namespace pkmcal
