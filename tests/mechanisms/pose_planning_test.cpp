// Pose planning (pose_selection.h) against known truth: on a simulated 3-PRS with
// manufacturing errors and offset reflectors, the 27 poses chosen for the whole plan must end
// measurably closer to the true machine than the 27 poses of the 3 x 3 x 3 grid, averaged over
// noise draws; the seed's 108-pose grid is measured alongside for docs/pose-planning.md.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/pose_selection.h"
#include "pkmcal/framework/random_stream.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "pkmcal/mechanisms/rps3/rps3_mechanism.h"
#include "support/test_machines.h"

using namespace pkmcal;

namespace {

struct Errors {
  double position = 0, orientation = 0;  // RMS over draws and evaluation inputs
  std::vector<double> position_by_draw;  // RMS over the evaluation inputs, per draw
};

// `draws` simulated experiments (seeds 1..draws: the true machine, reflector layout and noise
// of each seed are the same for every set of inputs of the same size), calibrated from the
// nominal with the whole plan; errors of the calibrated machine against the truth at `at`.
Errors Measure(const Mechanism& nominal, const std::vector<Eigen::VectorXd>& inputs,
               const std::vector<Eigen::VectorXd>& at, int draws, double noise,
               bool refine = true) {
  double p = 0, o = 0;
  int count = 0;
  Errors errors;
  CalibrationOptions options;
  options.refine = refine;
  for (int draw = 1; draw <= draws; ++draw) {
    ExperimentOptions experiment_options;
    experiment_options.inputs = inputs;
    experiment_options.noise_sigma = noise;
    experiment_options.perturb = 1e-3;
    experiment_options.seed = static_cast<std::uint64_t>(draw);
    const SimulatedExperiment experiment = SimulateExperiment(nominal, experiment_options);
    REQUIRE(experiment.skipped == 0);
    auto data = std::make_shared<MeasurementSet>(experiment.all.data);
    const Calibration calibration = Calibrate(nominal, data, GaussNewtonOptimizer(), options);
    double draw_p = 0;
    for (const Eigen::VectorXd& q : at) {
      const ForwardKinematicsResult truth = SolveForwardKinematics(*experiment.truth, q);
      REQUIRE(truth.converged());
      const ForwardKinematicsResult fk =
          SolveForwardKinematicsFrom(*calibration.identified, q, truth.pose);
      REQUIRE(fk.converged());
      const double e = (fk.pose.position - truth.pose.position).squaredNorm();
      p += e;
      draw_p += e;
      const double angle = RotationAngleBetween(fk.pose.rotation, truth.pose.rotation);
      o += angle * angle;
      ++count;
    }
    errors.position_by_draw.push_back(std::sqrt(draw_p / static_cast<double>(at.size())));
  }
  errors.position = std::sqrt(p / count);
  errors.orientation = std::sqrt(o / count);
  return errors;
}

std::vector<Eigen::VectorXd> Pick(const std::vector<Eigen::VectorXd>& all,
                                  const std::vector<int>& indices) {
  std::vector<Eigen::VectorXd> picked;
  for (const int i : indices) picked.push_back(all[static_cast<size_t>(i)]);
  return picked;
}

}  // namespace

TEST_CASE("27 planned poses calibrate a 3-PRS closer to the truth than the 3x3x3 grid",
          "[pose-planning]") {
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(testing::NominalDesign()));
  const double range = 0.075;
  // Candidates: plan-poses' default, 9 levels per input.
  const std::vector<Eigen::VectorXd> candidates = InputGrid(3, 9, range);
  const CandidateScreen screen = ScreenCandidates(nominal, candidates);
  REQUIRE(screen.usable.size() == candidates.size());  // the whole cube is reachable
  CalibrationOptions options;
  options.refine = true;
  const std::vector<DesignPart> design = PlanDesign(nominal, candidates, options, candidates);
  // The refinement's estimates are the calibration's result: its parts alone weigh.
  REQUIRE(design.size() == 9);  // 3 stages x 3 limbs
  for (const DesignPart& part : design) {
    CAPTURE(part.label);
    CHECK(part.weight == (part.label.find("limb-refinement") != std::string::npos ? 1.0 : 0.0));
    CHECK(part.position_weight.rows() == (part.weight == 1.0 ? part.parameters : 0));
  }
  RandomStream random(1);
  const std::vector<Eigen::VectorXd> planned =
      Pick(candidates, SelectPoseOptimal(design, 27, random));
  const std::vector<Eigen::VectorXd> grid27 = InputGrid(3, 3, range);
  std::vector<Eigen::VectorXd> grid108;  // the seed's identification half of the 6^3 grid
  const std::vector<Eigen::VectorXd> grid216 = InputGrid(3, 6, range);
  for (size_t i = 0; i < grid216.size(); ++i) {
    if (IsEvenGridCell(static_cast<int>(i), 3, 6)) grid108.push_back(grid216[i]);
  }
  // Errors over the 9^3 candidates, 16 draws of 10 um tracker noise.
  const int draws = 16;
  const double noise = 1e-5;
  const Errors planned_errors = Measure(nominal, planned, candidates, draws, noise);
  const Errors grid27_errors = Measure(nominal, grid27, candidates, draws, noise);
  const Errors grid108_errors = Measure(nominal, grid108, candidates, draws, noise);
  WARN("position rms: planned 27 " << planned_errors.position << " m, grid 27 "
                                   << grid27_errors.position << " m, grid 108 "
                                   << grid108_errors.position << " m");
  WARN("orientation rms: planned 27 " << planned_errors.orientation << " rad, grid 27 "
                                      << grid27_errors.orientation << " rad, grid 108 "
                                      << grid108_errors.orientation << " rad");
  int wins = 0;
  for (int k = 0; k < draws; ++k) {
    if (planned_errors.position_by_draw[static_cast<size_t>(k)] <
        grid27_errors.position_by_draw[static_cast<size_t>(k)]) {
      ++wins;
    }
  }
  WARN("planned closer than the grid in " << wins << " of " << draws << " draws");
  // Measured values: docs/pose-planning.md.
  CHECK(planned_errors.position < 0.97 * grid27_errors.position);
  CHECK(planned_errors.orientation < grid27_errors.orientation);
  CHECK(wins > draws / 2);
  // The prediction agrees with the ranking.
  const std::vector<std::vector<double>> model_noise =
      PlanNoise(nominal, candidates, options, noise, 1);
  const auto rms = [](const std::vector<PoseSigma>& sigmas) {
    double sum = 0;
    for (const PoseSigma& s : sigmas) sum += s.position_m * s.position_m;
    return std::sqrt(sum / static_cast<double>(sigmas.size()));
  };
  const double predicted_planned =
      rms(PredictDesign(nominal, planned, options, model_noise, candidates));
  const double predicted_grid27 =
      rms(PredictDesign(nominal, grid27, options, model_noise, candidates));
  const double predicted_grid108 =
      rms(PredictDesign(nominal, grid108, options, model_noise, candidates));
  WARN("predicted position rms: planned " << predicted_planned << " m, grid 27 " << predicted_grid27
                                          << " m, grid 108 " << predicted_grid108 << " m");
  CHECK(predicted_planned < predicted_grid27);
}

// Not run by default: the measurements of docs/pose-planning.md's criteria table
// (`pkmcal_tests "[.pose-planning-experiment]"`).
TEST_CASE("pose-planning criteria against known truth", "[.pose-planning-experiment]") {
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(testing::NominalDesign()));
  const double range = 0.075;
  const std::vector<Eigen::VectorXd> candidates = InputGrid(3, 9, range);
  CalibrationOptions options;
  options.refine = true;
  const std::vector<DesignPart> design = PlanDesign(nominal, candidates, options, candidates);
  const std::vector<Eigen::VectorXd> grid27 = InputGrid(3, 3, range);
  std::vector<Eigen::VectorXd> grid108;
  const std::vector<Eigen::VectorXd> grid216 = InputGrid(3, 6, range);
  for (size_t i = 0; i < grid216.size(); ++i) {
    if (IsEvenGridCell(static_cast<int>(i), 3, 6)) grid108.push_back(grid216[i]);
  }
  const int draws =
      std::getenv("PKMCAL_PLAN_DRAWS") ? std::atoi(std::getenv("PKMCAL_PLAN_DRAWS")) : 16;
  const double noise = 1e-5;
  const Errors grid27_errors = Measure(nominal, grid27, candidates, draws, noise);
  const Errors grid108_errors = Measure(nominal, grid108, candidates, draws, noise);
  std::vector<double> last_by_draw;
  const auto report = [&](const std::string& name, const std::vector<Eigen::VectorXd>& set,
                          bool refine = true, const Errors* against = nullptr) {
    const Errors e = Measure(nominal, set, candidates, draws, noise, refine);
    const Errors& base = against ? *against : grid27_errors;
    int wins = 0, wins_last = 0;
    for (size_t k = 0; k < static_cast<size_t>(draws); ++k) {
      wins += e.position_by_draw[k] < base.position_by_draw[k];
      if (!last_by_draw.empty()) wins_last += e.position_by_draw[k] < last_by_draw[k];
    }
    WARN(name << ": position " << e.position * 1e6 << " um, orientation " << e.orientation * 1e6
              << " urad, wins " << wins << "/" << draws << " (against the previous set "
              << wins_last << ")");
    last_by_draw = e.position_by_draw;
  };
  report("grid 27", grid27);
  report("grid 108", grid108);
  std::vector<int> grid27_indices;  // levels 0, 4, 8 of the 9-level candidates
  for (int a = 0; a < 9; a += 4)
    for (int b = 0; b < 9; b += 4)
      for (int c = 0; c < 9; c += 4) grid27_indices.push_back(81 * a + 9 * b + c);
  WARN("grid 27 pose criterion " << PoseCriterion(design, grid27_indices));
  {
    RandomStream random(1);
    const std::vector<int> chosen = SelectDOptimal(design, 27, random);
    WARN("D-optimal pose criterion " << PoseCriterion(design, chosen));
    report("D-optimal", Pick(candidates, chosen));
  }
  for (const double length : {0.0, 0.1}) {
    RandomStream random(1);
    SelectionOptions selection;
    selection.orientation_length = length;
    const std::vector<int> chosen = SelectPoseOptimal(design, 27, random, selection);
    WARN("I-optimal pose criterion " << PoseCriterion(design, chosen));
    report("I-optimal L=" + std::to_string(length), Pick(candidates, chosen));
  }
  for (const int count : {54, 108}) {
    RandomStream random(1);
    const std::vector<int> chosen = SelectPoseOptimal(design, count, random);
    WARN("I-optimal " << count << " pose criterion " << PoseCriterion(design, chosen));
    report("I-optimal " + std::to_string(count), Pick(candidates, chosen));
  }
  for (const int levels : {5, 7, 11}) {
    const std::vector<Eigen::VectorXd> other = InputGrid(3, levels, range);
    const std::vector<DesignPart> d = PlanDesign(nominal, other, options, candidates);
    RandomStream random(1);
    const std::vector<int> chosen = SelectPoseOptimal(d, 27, random);
    WARN("I-optimal from " << levels << "^3 pose criterion " << PoseCriterion(d, chosen));
    report("I-optimal from " + std::to_string(levels) + "^3", Pick(other, chosen));
  }
  // The staged steps alone (--seed-only).
  CalibrationOptions seed_options;
  const std::vector<DesignPart> seed_design =
      PlanDesign(nominal, candidates, seed_options, candidates);
  const Errors seed_grid = Measure(nominal, grid27, candidates, draws, noise, false);
  last_by_draw.clear();
  WARN("seed-only grid 27: position " << seed_grid.position * 1e6 << " um, orientation "
                                      << seed_grid.orientation * 1e6 << " urad");
  {
    RandomStream random(1);
    report("seed-only D-optimal", Pick(candidates, SelectDOptimal(seed_design, 27, random)), false,
           &seed_grid);
  }
  {
    RandomStream random(1);
    report("seed-only I-optimal", Pick(candidates, SelectPoseOptimal(seed_design, 27, random)),
           false, &seed_grid);
  }
  report("seed-only grid 108", grid108, false, &seed_grid);
}
