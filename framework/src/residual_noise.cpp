#include "pkmcal/framework/residual_noise.h"

#include <fmt/format.h>

#include <map>
#include <memory>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/reflector_frame.h"

namespace pkmcal {
namespace {

constexpr double kPoseNoiseStep = 1e-6;  // m or rad: central differences, error O(h^2)

Pose PoseOfPoints(const ReflectorPoints& points) {
  std::string why;
  const std::optional<Pose> tool = FrameFromReflectors(points.platform, &why);
  const std::optional<Pose> base = FrameFromReflectors(points.base, &why);
  if (!tool || !base) throw Error("fit verdict: a reflector triangle degenerated: " + why);
  return RelativePose(*base, *tool);
}

Eigen::Vector3d& Coordinate(ReflectorPoints& points, int k) {
  ReflectorTriangle& t = k < 9 ? points.platform : points.base;
  const int point = (k % 9) / 3;
  return point == 0 ? t.first : point == 1 ? t.second : t.third;
}

// The data residuals of every sub-problem of every stage named in `result`, built by `plan`
// at `parameters`, with the blocks set to `values` where given (so a builder whose starting
// values depend on the data still evaluates at the same parameters).
std::vector<std::vector<Eigen::VectorXd>> StageResiduals(
    const CalibrationPlan& plan, const CalibrationResult& result,
    std::vector<std::vector<std::unique_ptr<ParameterStore>>>* values) {
  std::map<std::string, const Stage*> by_name;
  for (const Stage& stage : plan.stages()) by_name[stage.name] = &stage;
  const bool record = values->empty();
  if (record) values->resize(result.stages.size());
  std::vector<std::vector<Eigen::VectorXd>> residuals(result.stages.size());
  for (size_t s = 0; s < result.stages.size(); ++s) {
    const auto found = by_name.find(result.stages[s].name);
    if (found == by_name.end()) continue;
    std::vector<SubProblem> parts = found->second->build(*result.parameters);
    for (size_t k = 0; k < parts.size(); ++k) {
      SubProblem& part = parts[k];
      if (record) {
        (*values)[s].push_back(CopyStore(*part.blocks));
      } else if (k < (*values)[s].size()) {
        for (const std::string& name : part.blocks->Names()) {
          if ((*values)[s][k]->Has(name)) {
            part.blocks->Get(name).value = (*values)[s][k]->Get(name).value;
          }
        }
        part.problem->Invalidate();
      }
      Eigen::VectorXd r;
      part.problem->Evaluate(&r, nullptr);
      residuals[s].push_back(std::move(r));
    }
  }
  return residuals;
}

}  // namespace

PoseCovariance MeasuredPoseCovariance(const Measurement& row, MeasurementForm form,
                                      const TrackerNoise& noise) {
  PoseCovariance covariance = PoseCovariance::Zero();
  if (form == MeasurementForm::kPose || !row.points) {
    covariance.topLeftCorner<3, 3>().diagonal().setConstant(noise.sigma * noise.sigma);
    covariance.bottomRightCorner<3, 3>().diagonal().setConstant(noise.sigma_rad * noise.sigma_rad);
    return covariance;
  }
  const Pose centre = PoseOfPoints(*row.points);
  Eigen::Matrix<double, 6, 18> J;
  for (int k = 0; k < 18; ++k) {
    ReflectorPoints plus = *row.points, minus = *row.points;
    Coordinate(plus, k)[k % 3] += kPoseNoiseStep;
    Coordinate(minus, k)[k % 3] -= kPoseNoiseStep;
    J.col(k) =
        (PoseDifference(centre, PoseOfPoints(plus)) - PoseDifference(centre, PoseOfPoints(minus))) /
        (2.0 * kPoseNoiseStep);
  }
  return noise.sigma * noise.sigma * J * J.transpose();
}

void ExpectResidualVariances(const Mechanism& start, const MeasurementSet& data,
                             const CalibrationOptions& options, const TrackerNoise& noise,
                             CalibrationResult& result) {
  std::vector<PoseCovariance> covariance;
  for (const Measurement& row : data.rows) {
    covariance.push_back(MeasuredPoseCovariance(row, data.form, noise));
  }
  std::vector<std::vector<std::unique_ptr<ParameterStore>>> values;
  const auto base = std::make_shared<const MeasurementSet>(data);
  (void)StageResiduals(*start.MakeCalibrationPlan(base, options), result, &values);
  // derivative[s][k].col(j): d(residuals)/d(pose coordinate j of their row)
  std::vector<std::vector<Eigen::MatrixXd>> derivative(result.stages.size());
  for (int j = 0; j < 6; ++j) {
    std::vector<std::vector<Eigen::VectorXd>> sides[2];
    for (int side = 0; side < 2; ++side) {
      auto moved = std::make_shared<MeasurementSet>(data);
      Vector6d delta = Vector6d::Zero();
      delta[j] = side == 0 ? kPoseNoiseStep : -kPoseNoiseStep;
      for (Measurement& row : moved->rows) row.pose = RetractPose(row.pose, delta);
      sides[side] = StageResiduals(*start.MakeCalibrationPlan(moved, options), result, &values);
    }
    for (size_t s = 0; s < result.stages.size(); ++s) {
      derivative[s].resize(sides[0][s].size());
      for (size_t k = 0; k < sides[0][s].size(); ++k) {
        if (derivative[s][k].size() == 0) {
          derivative[s][k] = Eigen::MatrixXd::Zero(sides[0][s][k].size(), 6);
        }
        if (sides[0][s][k].size() == sides[1][s][k].size()) {
          derivative[s][k].col(j) = (sides[0][s][k] - sides[1][s][k]) / (2.0 * kPoseNoiseStep);
        }
      }
    }
  }
  for (size_t s = 0; s < result.stages.size(); ++s) {
    for (size_t k = 0; k < result.stages[s].parts.size() && k < derivative[s].size(); ++k) {
      FitRecord& fit = result.stages[s].parts[k].fit;
      const Eigen::MatrixXd& D = derivative[s][k];
      fit.expected_variance = Eigen::VectorXd::Constant(fit.residuals.size(), 0.0);
      for (Eigen::Index i = 0; i < fit.residuals.size() && i < D.rows(); ++i) {
        const int row = fit.Row(i);
        if (row < 0 || row >= static_cast<int>(covariance.size())) continue;
        const Vector6d d = D.row(i).transpose();
        fit.expected_variance[i] = d.dot(covariance[static_cast<size_t>(row)] * d);
      }
    }
  }
}

}  // namespace pkmcal
