// The seed paper's experiment (its Section 4), in simulation: a 3-PRS with manufacturing
// errors of ~1 mm, measured by a laser tracker (reflectors ~24 mm above the spherical joints,
// 5 um noise per coordinate) in the 216 configurations of Eq. (24); 108 identify and 108
// validate (checkerboard split); the two-step calibration; and a table beside the seed's
// figures. Usage: 3prs_reference [--seed K] [--noise SIGMA_M]
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"

using namespace pkmcal;

namespace {

// Mean |plane residual| and mean |link-length residual| of a machine on measured rows: the
// quantities of the seed's Figs. 5 and 6.
std::pair<double, double> MeanClosureResiduals(const Mechanism& machine,
                                               const MeasurementSet& rows) {
  double plane = 0.0, length = 0.0;
  for (const Measurement& m : rows.rows) {
    Vector6d c;
    machine.EvaluateClosure(m.inputs, m.pose, &c);
    plane += c.head<3>().cwiseAbs().sum() / 3.0;
    length += c.tail<3>().cwiseAbs().sum() / 3.0;
  }
  return {plane / rows.rows.size(), length / rows.rows.size()};
}

int MaxIterations(const StageReport& stage) {
  int most = 0;
  for (const SubProblemReport& part : stage.parts) most = std::max(most, part.summary.iterations);
  return most;
}

}  // namespace

int main(int argc, char** argv) {
  ExperimentOptions options;
  options.perturb = 1e-3;
  options.noise_sigma = 5e-6;
  options.seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--seed")) options.seed = std::strtoull(argv[i + 1], nullptr, 10);
    if (!std::strcmp(argv[i], "--noise")) options.noise_sigma = std::strtod(argv[i + 1], nullptr);
  }
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(prs3::Prs3Design{}));
  const SimulatedExperiment experiment = SimulateExperiment(nominal, options);
  const auto identify = std::make_shared<MeasurementSet>(experiment.identify);

  const GaussNewtonOptimizer gauss_newton;
  const Calibration two_step = Calibrate(nominal, identify, gauss_newton);
  CalibrationOptions with_refinement;
  with_refinement.refine = true;
  const Calibration refined = Calibrate(nominal, identify, gauss_newton, with_refinement);

  const ValidationReport before = ValidateModel(nominal, experiment.validate);
  const ValidationReport after = ValidateModel(*two_step.identified, experiment.validate);
  const ValidationReport after_refine = ValidateModel(*refined.identified, experiment.validate);
  const ValidationReport floor = ValidateModel(*experiment.truth, experiment.validate);
  const MeasurementSet exact = NoiseFreePoses(*experiment.truth, experiment.validate);
  const ValidationReport after_exact = ValidateModel(*two_step.identified, exact);
  const ValidationReport refine_exact = ValidateModel(*refined.identified, exact);
  const auto [plane_residual, length_residual] =
      MeanClosureResiduals(*two_step.identified, experiment.identify);

  fmt::print(
      "The seed's 3-PRS experiment in simulation: {} identify / {} validate configurations,\n"
      "manufacturing errors ~{} m, tracker noise {} m per coordinate, seed {}.\n\n",
      experiment.identify.rows.size(), experiment.validate.rows.size(), options.perturb,
      options.noise_sigma, options.seed);
  fmt::print("{:<58}{:>12}{:>22}\n", "", "pkmcal", "seed (real machine)");
  auto row = [](const std::string& what, const std::string& ours, const std::string& seed) {
    fmt::print("{:<58}{:>12}{:>22}\n", what, ours, seed);
  };
  auto e = [](double x) { return fmt::format("{:.3e}", x); };
  row("step 1 (limb planes): Gauss-Newton iterations, worst limb",
      std::to_string(MaxIterations(two_step.result.stages[0])), "4");
  row("step 1: mean distance of joints to limb planes [m]", e(plane_residual), "< 5e-05");
  row("step 2 (planar PR linkages): iterations, worst limb",
      std::to_string(MaxIterations(two_step.result.stages[1])), "<= 5");
  row("step 2: mean link-length residual [m]", e(length_residual), "~2e-04");
  row("validation, nominal model: mean position error [m]", e(before.position->mean), "1.64e-02");
  row("validation, nominal model: mean orientation error [rad]", e(before.orientation->mean),
      "6.46e-02");
  row("validation, two-step: mean position error [m]", e(after.position->mean), "1.56e-04");
  row("validation, two-step: mean orientation error [rad]", e(after.orientation->mean), "1.13e-03");
  row("validation, two-step + refinement: position [m]", e(after_refine.position->mean), "-");
  row("validation, two-step + refinement: orientation [rad]", e(after_refine.orientation->mean),
      "-");
  row("noise floor (the true machine): position [m]", e(floor.position->mean), "-");
  row("noise floor (the true machine): orientation [rad]", e(floor.orientation->mean), "-");
  row("two-step vs noise-free truth: position [m]", e(after_exact.position->mean), "-");
  row("two-step vs noise-free truth: orientation [rad]", e(after_exact.orientation->mean), "-");
  row("refined vs noise-free truth: position [m]", e(refine_exact.position->mean), "-");
  row("refined vs noise-free truth: orientation [rad]", e(refine_exact.orientation->mean), "-");
  fmt::print(
      "\nThe seed's figures come from a real machine whose errors its model does not all\n"
      "have; in simulation the calibrated model reaches the tracker's noise floor. Orientation\n"
      "after step 2 stays above it (step 1 leaves the joints' tangential positions weakly\n"
      "determined); the joint refinement of each limb's ten parameters closes that gap.\n");
  return 0;
}
