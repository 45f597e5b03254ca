#include "pkmcal/framework/calibration_methods.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/LU>
#include <cmath>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/least_squares_problem.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal {
namespace {

std::vector<std::string> Names(const ParameterStore& store) { return store.Names(); }

std::vector<int> AmbientSizes(const ParameterStore& store) {
  std::vector<int> sizes;
  for (const std::string& name : store.Names()) {
    sizes.push_back(static_cast<int>(store.Get(name).value.size()));
  }
  return sizes;
}

// Copies the evaluated block values into the layout and builds that machine.
std::unique_ptr<Mechanism> MachineAt(const Mechanism& prototype, ParameterStore& layout,
                                     const std::vector<std::string>& names,
                                     const double* const* blocks) {
  for (size_t k = 0; k < names.size(); ++k) {
    Eigen::VectorXd& value = layout.Get(names[k]).value;
    value = Eigen::Map<const Eigen::VectorXd>(blocks[k], value.size());
  }
  return prototype.WithParameters(layout);
}

// Scatters a 6 x A matrix (A = total ambient size, blocks in order) into the per-block
// row-major Jacobians at rows [row, row + 6).
void Scatter(const Eigen::MatrixXd& J, const std::vector<int>& sizes, int row, int rows_total,
             double* const* jacobians) {
  int column = 0;
  for (size_t k = 0; k < sizes.size(); ++k) {
    if (jacobians[k]) {
      for (int i = 0; i < J.rows(); ++i) {
        for (int c = 0; c < sizes[k]; ++c)
          jacobians[k][(row + i) * sizes[k] + c] = J(i, column + c);
      }
    }
    column += sizes[k];
  }
  (void)rows_total;
}

Eigen::Matrix3d Hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d h;
  h << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return h;
}

// The inverse left Jacobian of SO(3): Log(Exp(d) X) = Log(X) + J_l^-1(Log X) d + O(d^2).
Eigen::Matrix3d InverseLeftJacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = Hat(phi);
  const double coefficient =
      theta < 1e-6
          ? 1.0 / 12.0
          : 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() - 0.5 * W + coefficient * W * W;
}

}  // namespace

const std::vector<std::string>& CalibrationMethodNames() {
  static const std::vector<std::string> names = {"two-step", "two-step+refine", "simultaneous",
                                                 "full-pose"};
  return names;
}

ClosureResiduals::ClosureResiduals(const Mechanism& prototype,
                                   std::shared_ptr<const MeasurementSet> data)
    : prototype_(prototype),
      data_(std::move(data)),
      layout_(prototype.Parameters()),
      names_(Names(*layout_)) {}

int ClosureResiduals::NumResiduals() const { return 6 * static_cast<int>(data_->rows.size()); }
std::vector<int> ClosureResiduals::BlockSizes() const { return AmbientSizes(*layout_); }

void ClosureResiduals::Evaluate(const double* const* blocks, double* residuals,
                                double* const* jacobians) const {
  const std::unique_ptr<Mechanism> machine = MachineAt(prototype_, *layout_, names_, blocks);
  const std::vector<int> sizes = AmbientSizes(*layout_);
  for (size_t row = 0; row < data_->rows.size(); ++row) {
    const Measurement& m = data_->rows[row];
    Vector6d c;
    machine->EvaluateClosure(m.inputs, m.pose, &c);
    Eigen::Map<Vector6d>(residuals + 6 * row) = c;
    if (jacobians) {
      Scatter(machine->ClosureParameterJacobian(m.inputs, m.pose), sizes, 6 * static_cast<int>(row),
              NumResiduals(), jacobians);
    }
  }
}

FullPoseResiduals::FullPoseResiduals(const Mechanism& prototype,
                                     std::shared_ptr<const MeasurementSet> data,
                                     double length_scale)
    : prototype_(prototype),
      data_(std::move(data)),
      length_scale_(length_scale),
      layout_(prototype.Parameters()),
      names_(Names(*layout_)) {
  for (const Measurement& m : data_->rows) warm_starts_.push_back(prototype.InitialGuess(m.inputs));
}

int FullPoseResiduals::NumResiduals() const { return 6 * static_cast<int>(data_->rows.size()); }
std::vector<int> FullPoseResiduals::BlockSizes() const { return AmbientSizes(*layout_); }

void FullPoseResiduals::Evaluate(const double* const* blocks, double* residuals,
                                 double* const* jacobians) const {
  const std::unique_ptr<Mechanism> machine = MachineAt(prototype_, *layout_, names_, blocks);
  const std::vector<int> sizes = AmbientSizes(*layout_);
  for (size_t row = 0; row < data_->rows.size(); ++row) {
    const Measurement& m = data_->rows[row];
    Eigen::Map<Vector6d> r(residuals + 6 * row);
    ForwardKinematicsResult fk = SolveForwardKinematicsFrom(*machine, m.inputs, warm_starts_[row]);
    if (!fk.converged()) fk = SolveForwardKinematics(*machine, m.inputs);
    if (!fk.converged()) {
      r.setConstant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    warm_starts_[row] = fk.pose;
    const Eigen::Vector3d phi = LogRotation(fk.pose.rotation * m.pose.rotation.transpose());
    r.head<3>() = fk.pose.position - m.pose.position;
    r.tail<3>() = length_scale_ * phi;
    if (!jacobians) continue;
    // Implicit differentiation of c(q, T, theta) = 0: dT = -J_T^-1 J_theta dtheta.
    Vector6d c;
    Matrix6d J_pose;
    machine->EvaluateClosure(m.inputs, fk.pose, &c, {&J_pose, nullptr});
    const Eigen::MatrixXd J_theta = machine->ClosureParameterJacobian(m.inputs, fk.pose);
    Eigen::MatrixXd dT = -Eigen::PartialPivLU<Matrix6d>(J_pose).solve(J_theta);
    dT.bottomRows<3>() = length_scale_ * InverseLeftJacobian(phi) * dT.bottomRows<3>();
    Scatter(dT, sizes, 6 * static_cast<int>(row), NumResiduals(), jacobians);
  }
}

namespace {

MethodResult FromCalibration(const std::string& method, Calibration&& calibration) {
  MethodResult result;
  result.method = method;
  result.identified = std::move(calibration.identified);
  result.converged = true;
  result.status = "converged";
  double squares = 0.0;
  int count = 0;
  for (const StageReport& stage : calibration.result.stages) {
    squares = 0.0;
    count = 0;
    for (const SubProblemReport& part : stage.parts) {
      result.summaries.push_back(part.summary);
      result.iterations += part.summary.iterations;
      result.evaluations += part.summary.evaluations;
      squares += std::pow(part.summary.final_rms(), 2) * part.analysis.num_residuals;
      count += part.analysis.num_residuals;
      if (!part.summary.converged() && result.converged) {
        result.converged = false;
        // "max-iterations (limb-planes, limb 1; nlopt: NLOPT_MAXEVAL_REACHED (5) ...)"
        const std::string& detail = part.summary.detail;
        result.status = fmt::format("{} ({}, {}{}{})", part.summary.TerminationText(), stage.name,
                                    part.label, detail.empty() ? "" : "; ", detail);
      }
    }
  }
  result.final_rms = count > 0 ? std::sqrt(squares / count) : 0.0;
  return result;
}

MethodResult SolveAllAtOnce(const std::string& method, const Mechanism& start,
                            std::shared_ptr<const MeasurementSet> data, const Optimizer& optimizer,
                            const PlanRunOptions& run_options) {
  std::unique_ptr<ParameterStore> parameters = start.Parameters();
  LeastSquaresProblem problem(parameters.get());
  std::vector<std::string> names = parameters->Names();
  if (method == "simultaneous") {
    problem.AddTerm(std::make_shared<ClosureResiduals>(start, data), names);
  } else {
    problem.AddTerm(std::make_shared<FullPoseResiduals>(start, data, start.PlatformRadius()),
                    names);
  }
  for (const std::string& name : names) problem.SetFree(name);
  const IdentificationAnalysis analysis = AnalyzeIdentification(problem);
  if (analysis.rank_deficient) {
    throw DegenerateDataError(fmt::format("{}: the data do not determine {}", method,
                                          fmt::join(analysis.null_space, ", ")));
  }
  MethodResult result;
  result.method = method;
  const SolverSummary summary = optimizer.Solve(problem, run_options.solver);
  result.summaries.push_back(summary);
  result.iterations = summary.iterations;
  result.evaluations = summary.evaluations;
  result.final_rms = summary.final_rms();
  result.converged = summary.converged();
  result.status = summary.detail.empty()
                      ? summary.TerminationText()
                      : fmt::format("{} ({})", summary.TerminationText(), summary.detail);
  result.identified = start.WithParameters(*parameters);
  return result;
}

}  // namespace

MethodResult RunCalibrationMethod(const std::string& method, const Mechanism& start,
                                  std::shared_ptr<const MeasurementSet> data,
                                  const Optimizer& optimizer, const PlanRunOptions& run_options) {
  if (method == "two-step" || method == "two-step+refine") {
    CalibrationOptions options;
    options.refine = method == "two-step+refine";
    return FromCalibration(method,
                           Calibrate(start, std::move(data), optimizer, options, run_options));
  }
  if (method == "simultaneous" || method == "full-pose") {
    return SolveAllAtOnce(method, start, std::move(data), optimizer, run_options);
  }
  throw UsageError(fmt::format("unknown method '{}' (valid: {})", method,
                               fmt::join(CalibrationMethodNames(), ", ")));
}

}  // namespace pkmcal
