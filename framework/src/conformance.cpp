#include "pkmcal/framework/conformance.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <optional>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/identifiability.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/framework/simulation.h"

namespace pkmcal {

std::string ConformanceCheck::Line() const {
  const char* verdict = skipped ? "SKIP" : passed ? "PASS" : "FAIL";
  std::string line = fmt::format("{} {:<28}", verdict, name);
  if (!skipped && !std::isnan(worst)) {
    line += fmt::format(" worst {:.3g} {} <= {:.3g}", worst, unit, tolerance);
  }
  if (!detail.empty()) line += "  (" + detail + ")";
  return line;
}

bool ConformanceReport::passed() const {
  return std::all_of(checks.begin(), checks.end(),
                     [](const ConformanceCheck& c) { return c.passed || c.skipped; });
}

std::vector<std::string> ConformanceReport::failed() const {
  std::vector<std::string> names;
  for (const ConformanceCheck& c : checks) {
    if (!c.passed && !c.skipped) names.push_back(c.name);
  }
  return names;
}

namespace {

struct KitMachine {
  std::string label;  // "nominal", "perturbed"
  std::unique_ptr<Mechanism> mechanism;
};

ConformanceCheck NewCheck(const std::string& name, double tolerance, const std::string& unit) {
  ConformanceCheck check;
  check.name = name;
  check.tolerance = tolerance;
  check.unit = unit;
  return check;
}

double KitPoseDistance(const Pose& a, const Pose& b) {
  return std::max((a.position - b.position).norm(), RotationAngleBetween(a.rotation, b.rotation));
}

// Keeps the worst value and where it was.
struct Worst {
  double value = 0.0;
  std::string where;
  void Update(double v, const std::string& at) {
    if (!(v <= value)) {  // NaN counts as worst
      value = v;
      where = at;
    }
  }
};

std::string FormatInputs(const Eigen::VectorXd& q) {
  std::string text;
  for (Eigen::Index k = 0; k < q.size(); ++k) text += fmt::format("{}{:.4g}", k ? "," : "", q[k]);
  return "q=" + text;
}

class Kit {
 public:
  Kit(const MechanismType& type, const ConformanceOptions& options)
      : options_(options), range_(options.range > 0.0 ? options.range : type.default_input_range) {
    MechanismType copy = type;
    registry_.Register(std::move(copy));
    type_ = &registry_.Find(type.name);
    if (options.model) {
      file_ = *options.model;
    } else {
      ModelWriter nominal;
      type_->write_default_nominal(nominal);
      file_ = ModelFile::Create(type_->name, std::move(nominal));
    }
  }

  double range() const { return range_; }

  // Builds the machines; throws what the mechanism throws.
  void BuildMachines() {
    std::unique_ptr<Mechanism> machine = CreateMechanism(registry_, *file_);
    RandomStream random(options_.seed);
    std::unique_ptr<Mechanism> perturbed = machine->Perturbed(options_.perturb, random);
    machines_.push_back({"nominal", std::move(machine)});
    machines_.push_back({"perturbed", std::move(perturbed)});
  }

  std::vector<Eigen::VectorXd> Grid() const {
    return InputGrid(type_->num_actuators, std::max(options_.grid_levels, 1), range_);
  }

  ConformanceCheck PoseJacobians() const {
    ConformanceCheck check =
        NewCheck("closure-jacobian-pose", options_.jacobian_tolerance, "relative");
    Worst worst;
    const double h = 1e-6;
    for (const KitMachine& m : machines_) {
      for (const Eigen::VectorXd& q : JacobianInputs()) {
        const Pose pose = NearAssembled(*m.mechanism, q);
        Vector6d c;
        Matrix6d J_pose;
        Eigen::MatrixXd J_q;
        m.mechanism->EvaluateClosure(q, pose, &c, {&J_pose, &J_q});
        if (J_q.rows() != 6 || J_q.cols() != q.size()) {
          throw Error(fmt::format("{}: the input Jacobian is {}x{}, not 6x{}", m.label, J_q.rows(),
                                  J_q.cols(), q.size()));
        }
        for (int k = 0; k < 6; ++k) {
          Vector6d delta = Vector6d::Zero();
          delta[k] = h;
          Vector6d plus, minus;
          m.mechanism->EvaluateClosure(q, RetractPose(pose, delta), &plus);
          m.mechanism->EvaluateClosure(q, RetractPose(pose, -delta), &minus);
          const Vector6d analytic = J_pose.col(k);
          worst.Update(((plus - minus) / (2 * h) - analytic).norm() / (1.0 + analytic.norm()),
                       fmt::format("{}, {}, pose column {}", m.label, FormatInputs(q), k + 1));
        }
        for (Eigen::Index k = 0; k < q.size(); ++k) {
          Eigen::VectorXd dq = Eigen::VectorXd::Zero(q.size());
          dq[k] = h;
          Vector6d plus, minus;
          m.mechanism->EvaluateClosure(q + dq, pose, &plus);
          m.mechanism->EvaluateClosure(q - dq, pose, &minus);
          const Eigen::VectorXd analytic = J_q.col(k);
          worst.Update(((plus - minus) / (2 * h) - analytic).norm() / (1.0 + analytic.norm()),
                       fmt::format("{}, {}, input column {}", m.label, FormatInputs(q), k + 1));
        }
      }
    }
    return Finish(check, worst);
  }

  ConformanceCheck ParameterJacobians() const {
    ConformanceCheck check =
        NewCheck("closure-jacobian-parameters", options_.jacobian_tolerance, "relative");
    Worst worst;
    const double h = 1e-6;
    for (const KitMachine& m : machines_) {
      std::unique_ptr<ParameterStore> parameters;
      try {
        parameters = m.mechanism->Parameters();
      } catch (const Error& e) {
        check.skipped = true;
        check.detail = e.what();
        return check;
      }
      if (!parameters) throw Error(m.label + ": Parameters() returned nothing");
      for (const Eigen::VectorXd& q : JacobianInputs()) {
        const Pose pose = NearAssembled(*m.mechanism, q);
        const Eigen::MatrixXd J_theta = m.mechanism->ClosureParameterJacobian(q, pose);
        int column = 0;
        for (const std::string& name : parameters->Names()) {
          const ParameterBlock& block = parameters->Get(name);
          if (column + block.value.size() > J_theta.cols() || J_theta.rows() != 6) {
            throw Error(fmt::format("{}: the parameter Jacobian is {}x{}, too small for block {}",
                                    m.label, J_theta.rows(), J_theta.cols(), name));
          }
          const Eigen::MatrixXd P = block.manifold->PlusJacobian(block.value);
          const Eigen::MatrixXd analytic = J_theta.middleCols(column, block.value.size()) * P;
          for (int t = 0; t < block.manifold->TangentSize(); ++t) {
            auto closure_at = [&](double step) {
              const std::unique_ptr<ParameterStore> moved = CopyStore(*parameters);
              Eigen::VectorXd delta = Eigen::VectorXd::Zero(block.manifold->TangentSize());
              delta[t] = step;
              moved->Get(name).value = block.manifold->Plus(block.value, delta);
              Vector6d value;
              m.mechanism->WithParameters(*moved)->EvaluateClosure(q, pose, &value);
              return value;
            };
            const Eigen::VectorXd fd = (closure_at(h) - closure_at(-h)) / (2 * h);
            worst.Update((fd - analytic.col(t)).norm() / (1.0 + analytic.col(t).norm()),
                         fmt::format("{}, {}, {}[{}]", m.label, FormatInputs(q), name, t + 1));
          }
          column += static_cast<int>(block.value.size());
        }
        if (column != J_theta.cols()) {
          throw Error(fmt::format("{}: the parameter Jacobian has {} columns, the blocks {}",
                                  m.label, J_theta.cols(), column));
        }
      }
    }
    return Finish(check, worst);
  }

  ConformanceCheck InverseOfForward() const {
    ConformanceCheck check = NewCheck("ik-fk", options_.ik_tolerance, "m or rad");
    Worst worst;
    int points = 0, failures = 0;
    std::string first_failure;
    for (const KitMachine& m : machines_) {
      for (const Eigen::VectorXd& q : Grid()) {
        ++points;
        const ForwardKinematicsResult fk = SolveForwardKinematics(*m.mechanism, q);
        std::string failure;
        if (!fk.converged()) {
          failure = "forward kinematics: " + fk.Describe();
        } else {
          const InverseKinematicsResult ik = m.mechanism->InverseKinematics(fk.pose);
          if (!ik.ok) {
            failure = "inverse kinematics: " + ik.failure;
          } else if (ik.inputs.size() != q.size()) {
            failure = fmt::format("inverse kinematics gave {} inputs", ik.inputs.size());
          } else {
            worst.Update((ik.inputs - q).lpNorm<Eigen::Infinity>(),
                         fmt::format("{}, {}", m.label, FormatInputs(q)));
          }
        }
        if (!failure.empty()) {
          ++failures;
          if (first_failure.empty()) {
            first_failure = fmt::format("{}, {}: {}", m.label, FormatInputs(q), failure);
          }
        }
      }
    }
    Finish(check, worst);
    check.detail = fmt::format("{} grid points over +-{:.3g}{}", points, range_,
                               worst.where.empty() ? "" : "; worst at " + worst.where);
    if (failures > 0) {
      check.passed = false;
      check.detail =
          fmt::format("{} of {} grid points failed, first {}", failures, points, first_failure);
    }
    return check;
  }

  ConformanceCheck ForwardOfInverse() const {
    ConformanceCheck check = NewCheck("fk-ik", options_.pose_tolerance, "m or rad");
    Worst worst;
    int points = 0, failures = 0;
    std::string first_failure;
    for (const KitMachine& m : machines_) {
      for (const Eigen::VectorXd& q : Grid()) {
        const ForwardKinematicsResult fk = SolveForwardKinematics(*m.mechanism, q);
        if (!fk.converged()) continue;  // ik-fk reports it
        ++points;
        std::string failure;
        // The parasitic motion first: FK's pose is complete by its independent coordinates.
        const Eigen::VectorXd v = m.mechanism->IndependentCoordinatesOf(fk.pose);
        std::string why;
        const std::optional<Pose> same = m.mechanism->CompletePose(v, &why);
        if (!same) {
          failure = "CompletePose of FK's own pose: " + why;
        } else {
          worst.Update(KitPoseDistance(*same, fk.pose),
                       fmt::format("{}, CompletePose at {}", m.label, FormatInputs(q)));
          // A pose FK did not make: the independent coordinates moved by 1 mm or 1 mrad.
          const Eigen::VectorXd moved = v + Eigen::VectorXd::Constant(v.size(), 1e-3);
          const std::optional<Pose> target = m.mechanism->CompletePose(moved, &why);
          if (!target) {
            failure = "CompletePose: " + why;
          } else {
            const InverseKinematicsResult ik = m.mechanism->InverseKinematics(*target);
            if (!ik.ok) {
              failure = "inverse kinematics: " + ik.failure;
            } else {
              const ForwardKinematicsResult back = SolveForwardKinematics(*m.mechanism, ik.inputs);
              if (!back.converged()) {
                failure = "forward kinematics at IK's inputs: " + back.Describe();
              } else {
                worst.Update(KitPoseDistance(back.pose, *target),
                             fmt::format("{}, near {}", m.label, FormatInputs(q)));
              }
            }
          }
        }
        if (!failure.empty()) {
          ++failures;
          if (first_failure.empty()) {
            first_failure = fmt::format("{}, near {}: {}", m.label, FormatInputs(q), failure);
          }
        }
      }
    }
    Finish(check, worst);
    if (failures > 0) {
      check.passed = false;
      check.detail =
          fmt::format("{} of {} poses failed, first {}", failures, points, first_failure);
    }
    return check;
  }

  ConformanceCheck ReadBack() const {
    ConformanceCheck check = NewCheck("model-read-back", options_.same_kinematics, "m or rad");
    Worst worst;
    for (const KitMachine& m : machines_) {
      const std::unique_ptr<Mechanism> from_file = WrittenAndRead(*m.mechanism);
      CompareKinematics(*m.mechanism, *from_file, m.label + ", read back", worst);
      std::unique_ptr<ParameterStore> parameters;
      try {
        parameters = m.mechanism->Parameters();
      } catch (const Error&) {
        continue;  // closure-jacobian-parameters says so
      }
      if (parameters) {
        CompareKinematics(*m.mechanism, *m.mechanism->WithParameters(*parameters),
                          m.label + ", WithParameters(Parameters())", worst);
      }
    }
    return Finish(check, worst);
  }

  ConformanceCheck ReExpression() const {
    ConformanceCheck check = NewCheck("re-expression", options_.same_kinematics, "m or rad");
    Worst worst;
    Pose base, tool;
    base.rotation = RotationFromEulerUVW(0.003, -0.002, 0.01);
    base.position = {0.002, -0.001, 0.003};
    tool.rotation = RotationFromEulerUVW(0.001, 0.002, -0.01);
    tool.position = {0.001, 0.002, 0.024};
    for (const KitMachine& m : machines_) {
      const std::unique_ptr<Mechanism> moved = m.mechanism->ReExpressed(base, tool);
      for (const Eigen::VectorXd& q : InputGrid(type_->num_actuators, 2, 0.5 * range_)) {
        const ForwardKinematicsResult fk = SolveForwardKinematics(*m.mechanism, q);
        const ForwardKinematicsResult other = SolveForwardKinematics(*moved, q);
        if (!fk.converged() || !other.converged()) {
          throw Error(fmt::format(
              "{}, {}: forward kinematics {}", m.label, FormatInputs(q),
              fk.converged() ? "of the re-expressed machine: " + other.Describe() : fk.Describe()));
        }
        worst.Update(KitPoseDistance(other.pose, base.Inverse() * fk.pose * tool),
                     fmt::format("{}, {}", m.label, FormatInputs(q)));
      }
    }
    return Finish(check, worst);
  }

  ConformanceCheck Perturbation() const {
    ConformanceCheck check = NewCheck("perturbation", options_.same_kinematics, "m or rad");
    const Mechanism& nominal = *machines_[0].mechanism;
    const Mechanism& perturbed = *machines_[1].mechanism;
    Worst worst;
    // The same seed, the same machine.
    RandomStream again(options_.seed);
    const std::unique_ptr<Mechanism> twin = nominal.Perturbed(options_.perturb, again);
    CompareKinematics(perturbed, *twin, "the same seed twice", worst);
    // Through the model file.
    CompareKinematics(perturbed, *WrittenAndRead(perturbed), "perturbed, read back", worst);
    // It moved: FK differs from the nominal's by a sizeable fraction of the scale.
    double moved = 0.0;
    int points = 0;
    for (const Eigen::VectorXd& q : InputGrid(type_->num_actuators, 2, 0.5 * range_)) {
      const ForwardKinematicsResult a = SolveForwardKinematics(nominal, q);
      const ForwardKinematicsResult b = SolveForwardKinematics(perturbed, q);
      if (!a.converged() || !b.converged()) continue;
      moved += (a.pose.position - b.pose.position).norm();
      ++points;
    }
    moved = points > 0 ? moved / points : 0.0;
    std::string unchanged;
    int blocks = 0, num_unchanged = 0;
    try {
      const std::unique_ptr<ParameterStore> p0 = nominal.Parameters();
      const std::unique_ptr<ParameterStore> p1 = perturbed.Parameters();
      for (const std::string& name : p0->Names()) {
        if (name.size() >= 5 && name.compare(name.size() - 5, 5, ".gain") == 0) continue;
        ++blocks;
        if ((p0->Get(name).value - p1->Get(name).value).lpNorm<Eigen::Infinity>() == 0.0) {
          unchanged += (unchanged.empty() ? "" : ", ") + name;
          ++num_unchanged;
        }
      }
    } catch (const Error&) {
      // no Parameters(): the FK motion alone tells
    }
    Finish(check, worst);
    check.detail = fmt::format("FK moved by {:.3g} m on average for a scale of {:.3g} m", moved,
                               options_.perturb);
    if (!unchanged.empty()) check.detail += "; unchanged blocks: " + unchanged;
    if (!(moved >= 0.1 * options_.perturb)) {
      check.passed = false;
      check.detail =
          fmt::format("Perturbed({:.3g}) moved forward kinematics by only {:.3g} m on average",
                      options_.perturb, moved);
    } else if (blocks > 0 && num_unchanged == blocks) {
      check.passed = false;
      check.detail = "Perturbed changed no parameter block";
    }
    return check;
  }

  ConformanceCheck Identifiability() const {
    ConformanceCheck check = NewCheck("identifiability", options_.floor_ratio, "x floor");
    const Mechanism& nominal = *machines_[0].mechanism;
    CalibrationOptions calibration;
    calibration.refine = true;
    if (const std::optional<std::string> structural =
            StructuralDeficiency(nominal, calibration, {}, range_)) {
      check.worst = std::numeric_limits<double>::quiet_NaN();
      check.detail = "structural, on exact data of a full grid: " + *structural;
      return check;
    }
    ExperimentOptions experiment;
    experiment.levels = IdentifiabilityGridLevels(type_->num_actuators);
    experiment.range = range_;
    experiment.noise_sigma = options_.noise;
    experiment.perturb = options_.perturb;
    experiment.seed = options_.seed;
    const SimulatedExperiment sim = SimulateExperiment(nominal, experiment);
    auto identify = std::make_shared<const MeasurementSet>(sim.identify);
    const Calibration result =
        Calibrate(nominal, identify, GaussNewtonOptimizer(), calibration, PlanRunOptions{});
    int parts = 0;
    for (const StageReport& stage : result.result.stages) {
      for (const SubProblemReport& part : stage.parts) {
        ++parts;
        if (!part.summary.converged()) {
          check.worst = std::numeric_limits<double>::quiet_NaN();
          check.detail = fmt::format("stage '{}', {}: did not converge ({})", stage.name,
                                     part.label, part.summary.TerminationText());
          return check;
        }
        if (part.analysis.rank_deficient) {
          check.worst = std::numeric_limits<double>::quiet_NaN();
          check.detail =
              fmt::format("stage '{}', {}: rank deficient at the solution ({})", stage.name,
                          part.label, fmt::join(part.analysis.null_space, ", "));
          return check;
        }
      }
    }
    const ValidationReport identified = ValidateModel(*result.identified, sim.validate);
    const ValidationReport floor = ValidateModel(*sim.truth, sim.validate);
    if (!identified.position || !floor.position || identified.fk_failures > 0) {
      check.worst = std::numeric_limits<double>::quiet_NaN();
      check.detail = fmt::format(
          "the identified machine fails forward kinematics on {} of {} "
          "held-out rows",
          identified.fk_failures, identified.poses);
      return check;
    }
    const double position = identified.position->mean / floor.position->mean;
    const double orientation = identified.orientation->mean / floor.orientation->mean;
    check.worst = std::max(position, orientation);
    check.passed = check.worst <= check.tolerance;
    check.detail = fmt::format(
        "{} sub-problems converged, full rank; {} identify rows, {} held out: mean position "
        "error {:.3g} m (floor {:.3g} m), orientation {:.3g} rad (floor {:.3g} rad)",
        parts, sim.identify.rows.size(), sim.validate.rows.size(), identified.position->mean,
        floor.position->mean, identified.orientation->mean, floor.orientation->mean);
    return check;
  }

 private:
  // A few inputs inside the range, no two actuators alike.
  std::vector<Eigen::VectorXd> JacobianInputs() const {
    const int n = type_->num_actuators;
    return {Eigen::VectorXd::LinSpaced(n, -0.4 * range_, 0.5 * range_),
            Eigen::VectorXd::LinSpaced(n, 0.3 * range_, -0.2 * range_)};
  }

  // Off the assembled pose, so no residual is zero by construction. Where forward kinematics
  // fails (a wrong pose Jacobian breaks Newton) the mechanism's initial guess serves: the
  // derivatives are checked all the same.
  static Pose NearAssembled(const Mechanism& machine, const Eigen::VectorXd& q) {
    const ForwardKinematicsResult fk = SolveForwardKinematics(machine, q);
    Vector6d offset;
    offset << 1e-3, -2e-3, 1.5e-3, 0.01, -0.02, 0.015;
    return RetractPose(fk.converged() ? fk.pose : machine.InitialGuess(q), offset);
  }

  std::unique_ptr<Mechanism> WrittenAndRead(const Mechanism& machine) const {
    ModelWriter identified;
    machine.WriteIdentified(identified);
    const ModelFile written = file_->WithIdentified(std::move(identified));
    return CreateMechanism(registry_, ModelFile::Parse(written.Format(), "written model"));
  }

  void CompareKinematics(const Mechanism& a, const Mechanism& b, const std::string& label,
                         Worst& worst) const {
    for (const Eigen::VectorXd& q : InputGrid(type_->num_actuators, 2, 0.5 * range_)) {
      const ForwardKinematicsResult fa = SolveForwardKinematics(a, q);
      const ForwardKinematicsResult fb = SolveForwardKinematics(b, q);
      if (!fa.converged() || !fb.converged()) {
        throw Error(fmt::format("{}, {}: forward kinematics: {}", label, FormatInputs(q),
                                fa.converged() ? fb.Describe() : fa.Describe()));
      }
      worst.Update(KitPoseDistance(fa.pose, fb.pose),
                   fmt::format("{}, {}", label, FormatInputs(q)));
    }
  }

  static ConformanceCheck Finish(ConformanceCheck& check, const Worst& worst) {
    check.worst = worst.value;
    check.passed = worst.value <= check.tolerance;
    if (!worst.where.empty()) check.detail = "worst at " + worst.where;
    return check;
  }

  ConformanceOptions options_;
  double range_;
  MechanismRegistry registry_;
  const MechanismType* type_ = nullptr;
  std::optional<ModelFile> file_;
  std::vector<KitMachine> machines_;
};

// Runs one check; what it throws is its failure.
template <typename F>
ConformanceCheck RunCheck(const std::string& name, F&& check) {
  try {
    return check();
  } catch (const std::exception& e) {
    ConformanceCheck failed;
    failed.name = name;
    failed.worst = std::numeric_limits<double>::quiet_NaN();
    failed.detail = std::string("threw: ") + e.what();
    return failed;
  } catch (...) {
    ConformanceCheck failed;
    failed.name = name;
    failed.worst = std::numeric_limits<double>::quiet_NaN();
    failed.detail = "threw an exception that is not a std::exception";
    return failed;
  }
}

}  // namespace

ConformanceReport CheckMechanism(const MechanismType& type, const ConformanceOptions& options) {
  ConformanceReport report;
  report.mechanism = type.name;
  report.machine = options.model ? "the model file's machine" : "the default design";
  Kit kit(type, options);
  const ConformanceCheck built = RunCheck("build", [&] {
    kit.BuildMachines();
    ConformanceCheck ok;
    ok.name = "build";
    ok.passed = true;
    return ok;
  });
  if (!built.passed) {
    report.checks.push_back(built);
    return report;
  }
  report.checks.push_back(RunCheck("closure-jacobian-pose", [&] { return kit.PoseJacobians(); }));
  report.checks.push_back(
      RunCheck("closure-jacobian-parameters", [&] { return kit.ParameterJacobians(); }));
  report.checks.push_back(RunCheck("ik-fk", [&] { return kit.InverseOfForward(); }));
  report.checks.push_back(RunCheck("fk-ik", [&] { return kit.ForwardOfInverse(); }));
  report.checks.push_back(RunCheck("model-read-back", [&] { return kit.ReadBack(); }));
  report.checks.push_back(RunCheck("re-expression", [&] { return kit.ReExpression(); }));
  report.checks.push_back(RunCheck("perturbation", [&] { return kit.Perturbation(); }));
  if (options.identifiability) {
    report.checks.push_back(RunCheck("identifiability", [&] { return kit.Identifiability(); }));
  }
  return report;
}

}  // namespace pkmcal
