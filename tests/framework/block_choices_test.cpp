// Fixed blocks and priors (block_choices.h) as RunPlan applies them: a prior on a linear 1-D
// problem against the closed-form weighted mean; on the 3-PRS, a fixed block stays at its
// start while the others reach the truth, a prior of sigma -> 0 equals the fix and of
// sigma -> inf equals the free fit; names that match nothing are refused.
#include "pkmcal/framework/block_choices.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "support/test_machines.h"

using namespace pkmcal;
using Catch::Matchers::Contains;

namespace {

/// r_i = x - y_i over one scalar block: least squares gives the mean of y.
class Offsets final : public Constraint {
 public:
  explicit Offsets(std::vector<double> y) : y_(std::move(y)) {}
  std::string Name() const override { return "offsets"; }
  int NumResiduals() const override { return static_cast<int>(y_.size()); }
  std::vector<int> BlockSizes() const override { return {1}; }
  std::vector<std::string> BlockRoles() const override { return {"x"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    for (size_t i = 0; i < y_.size(); ++i) {
      residuals[i] = blocks[0][0] - y_[i];
      if (jacobians && jacobians[0]) jacobians[0][i] = 1.0;
    }
  }

 private:
  std::vector<double> y_;
};

CalibrationPlan OneDimensionalPlan(double start, const std::vector<double>& y) {
  CalibrationPlan plan;
  plan.initial().AddScalar("x", start);
  plan.AddStage({"mean", {}, {"x"}, {"x"}, [y](const ParameterStore& parameters) {
                   std::vector<SubProblem> parts(1);
                   SubProblem& part = parts[0];
                   part.label = "all";
                   part.blocks->Add(parameters.Get("x"));
                   part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
                   part.problem->AddTerm(std::make_shared<Offsets>(y), {"x"});
                   part.problem->SetFree("x");
                   part.write_back = [](const ParameterStore& solved, ParameterStore& out) {
                     out.Put(solved.Get("x"));
                   };
                   return parts;
                 }});
  return plan;
}

prs3::Prs3Mechanism Nominal() {
  return prs3::Prs3Mechanism(prs3::NominalGeometry(testing::NominalDesign()));
}

SimulatedExperiment Experiment(std::uint64_t seed, double noise) {
  ExperimentOptions options;
  options.perturb = 1e-3;
  options.noise_sigma = noise;
  options.seed = seed;
  return SimulateExperiment(Nominal(), options);
}

const prs3::Prs3Geometry& GeometryOf(const Mechanism& machine) {
  return dynamic_cast<const prs3::Prs3Mechanism&>(machine).geometry();
}

Calibration RunWith(const Mechanism& start, const MeasurementSet& data, BlockChoices choices) {
  CalibrationOptions options;
  options.refine = true;
  PlanRunOptions run;
  run.choices = std::move(choices);
  return Calibrate(start, std::make_shared<MeasurementSet>(data), GaussNewtonOptimizer(), options,
                   run);
}

}  // namespace

TEST_CASE("MatchesBlockPattern: whole names, * for any run", "[choices]") {
  CHECK(MatchesBlockPattern("limb1.l", "limb1.l"));
  CHECK_FALSE(MatchesBlockPattern("limb1.l", "limb1.lx"));
  CHECK_FALSE(MatchesBlockPattern("limb1.l", "limb11.l"));
  CHECK(MatchesBlockPattern("limb*.l", "limb1.l"));
  CHECK(MatchesBlockPattern("limb*.l", "limb23.l"));
  CHECK_FALSE(MatchesBlockPattern("limb*.l", "limb1.qhat"));
  CHECK(MatchesBlockPattern("*", "leg3.L"));
  CHECK(MatchesBlockPattern("limb1.*", "limb1.r_Q"));
  CHECK(MatchesBlockPattern("*.*", "a.b"));
  CHECK_FALSE(MatchesBlockPattern("*.*", "ab"));
  CHECK(MatchesBlockPattern("l*b*.*l", "limb1.l"));
}

TEST_CASE("A prior on a linear 1-D problem gives the closed-form weighted mean", "[choices]") {
  const std::vector<double> y = {1.0, 1.3, 0.8, 1.1, 1.4, 0.9};
  const double n = static_cast<double>(y.size());
  double sum = 0.0;
  for (double v : y) sum += v;
  const double centre = 1.0, sigma_prior = 0.1;
  SECTION("known residual scale: (sum y / s^2 + x0 / sp^2) / (n / s^2 + 1 / sp^2)") {
    const double s = 0.2;
    BlockChoices choices;
    choices.priors = {{"x", sigma_prior}};
    choices.residual_scale = s;
    PlanRunOptions run;
    run.choices = choices;
    const CalibrationResult result =
        RunPlan(OneDimensionalPlan(centre, y), GaussNewtonOptimizer(), run);
    const double expected = (sum / (s * s) + centre / (sigma_prior * sigma_prior)) /
                            (n / (s * s) + 1.0 / (sigma_prior * sigma_prior));
    CHECK(result.parameters->Get("x").value[0] == Approx(expected).epsilon(1e-12));
    REQUIRE(result.stages[0].parts[0].priors.size() == 1);
    // The pull: |x - x0| / sqrt(sp^2 - posterior variance), the posterior variance being
    // s_hat^2 / (n + s^2 / sp^2) with s_hat^2 the residual variance over all n + 1 rows
    // (the prior's row (s / sp)(x - x0) among them) and n - 1 + 1 = n degrees of freedom.
    double rss = (s / sigma_prior) * (expected - centre) * (s / sigma_prior) * (expected - centre);
    for (double v : y) rss += (expected - v) * (expected - v);
    const double posterior = (rss / n) / (n + (s * s) / (sigma_prior * sigma_prior));
    CHECK(result.stages[0].parts[0].priors[0].pull ==
          Approx(std::abs(expected - centre) / std::sqrt(sigma_prior * sigma_prior - posterior))
              .epsilon(1e-9));
  }
  SECTION("estimated scale: the weighted mean with s^2 = sum (y - mean)^2 / (n - 1)") {
    BlockChoices choices;
    choices.priors = {{"x", sigma_prior}};
    PlanRunOptions run;
    run.choices = choices;
    const CalibrationResult result =
        RunPlan(OneDimensionalPlan(centre, y), GaussNewtonOptimizer(), run);
    const double x = result.parameters->Get("x").value[0];
    // The data alone determine x: their own fit (the mean) gives the scale.
    double ss = 0.0;
    for (double v : y) ss += (v - sum / n) * (v - sum / n);
    const double s2 = ss / (n - 1.0);
    const double expected = (sum / s2 + centre / (sigma_prior * sigma_prior)) /
                            (n / s2 + 1.0 / (sigma_prior * sigma_prior));
    CHECK(x == Approx(expected).epsilon(1e-12));
    CHECK(x > centre);
    CHECK(x < sum / n);  // between the prior's centre and the data's mean
  }
  SECTION("a fixed block stays, and a sub-problem with nothing free is not solved") {
    BlockChoices choices;
    choices.fixed = {"x"};
    PlanRunOptions run;
    run.choices = choices;
    const CalibrationResult result =
        RunPlan(OneDimensionalPlan(centre, y), GaussNewtonOptimizer(), run);
    CHECK(result.parameters->Get("x").value[0] == centre);
    CHECK(result.stages[0].parts[0].summary.iterations == 0);
    CHECK(result.stages[0].parts[0].fixed == std::vector<std::string>{"x"});
  }
  SECTION("a name that matches no block is refused, naming it") {
    for (int kind = 0; kind < 2; ++kind) {
      BlockChoices choices;
      if (kind == 0) choices.fixed = {"y*"};
      if (kind == 1) choices.priors = {{"limb1.l", 1.0}};
      PlanRunOptions run;
      run.choices = choices;
      CHECK_THROWS_WITH(RunPlan(OneDimensionalPlan(centre, y), GaussNewtonOptimizer(), run),
                        Contains(kind == 0 ? "--fix 'y*'" : "--prior 'limb1.l'"));
    }
  }
}

TEST_CASE("3-PRS: a fixed block keeps its start and the rest reaches the truth", "[choices]") {
  const SimulatedExperiment experiment = Experiment(5, 0.0);
  const prs3::Prs3Geometry& truth = GeometryOf(*experiment.truth);
  // The start: nominal, except limb 2's link length, which is the truth's.
  prs3::Prs3Geometry start_geometry = prs3::NominalGeometry(testing::NominalDesign());
  start_geometry.limbs[1].l = truth.limbs[1].l;
  const prs3::Prs3Mechanism start(start_geometry);
  BlockChoices choices;
  choices.fixed = {"limb2.l"};
  const Calibration calibration = RunWith(start, experiment.identify, choices);
  const prs3::Prs3Geometry& identified = GeometryOf(*calibration.identified);
  CHECK(identified.limbs[1].l == truth.limbs[1].l);  // exactly its start
  for (int limb = 0; limb < 3; ++limb) {
    CAPTURE(limb);
    CHECK(std::abs(identified.limbs[limb].l - truth.limbs[limb].l) < 1e-9);
    CHECK((identified.limbs[limb].s - truth.limbs[limb].s).norm() < 1e-9);
  }
  const ValidationReport report = ValidateModel(*calibration.identified, experiment.validate);
  CHECK(report.fk_failures == 0);
  CHECK(report.position->max < 1e-9);
  // The fix is reported where it applied: stages planar-linkages and limb-refinement, limb 2.
  int reported = 0;
  for (const StageReport& stage : calibration.result.stages) {
    for (const SubProblemReport& part : stage.parts) {
      if (!part.fixed.empty()) {
        CHECK(part.limb == 2);
        CHECK(part.fixed == std::vector<std::string>{"limb2.l"});
        ++reported;
      }
    }
  }
  CHECK(reported == 2);
}

TEST_CASE("3-PRS: a prior of sigma -> 0 equals the fix, sigma -> inf the free fit", "[choices]") {
  const SimulatedExperiment experiment = Experiment(8, 5e-6);
  const prs3::Prs3Mechanism start = Nominal();
  const Calibration free = RunWith(start, experiment.identify, {});
  BlockChoices fix;
  fix.fixed = {"limb*.l"};
  const Calibration fixed = RunWith(start, experiment.identify, fix);
  BlockChoices tight, loose;
  tight.priors = {{"limb*.l", 1e-11}};
  loose.priors = {{"limb*.l", 1e3}};
  const Calibration tight_run = RunWith(start, experiment.identify, tight);
  const Calibration loose_run = RunWith(start, experiment.identify, loose);
  const prs3::Prs3Geometry &f = GeometryOf(*free.identified), &x = GeometryOf(*fixed.identified),
                           &t = GeometryOf(*tight_run.identified),
                           &o = GeometryOf(*loose_run.identified), &s = GeometryOf(start);
  for (int limb = 0; limb < 3; ++limb) {
    CAPTURE(limb);
    CHECK(x.limbs[limb].l == s.limbs[limb].l);
    CHECK(std::abs(f.limbs[limb].l - s.limbs[limb].l) > 1e-5);  // the data move it when free
    // sigma -> 0: the fixed fit (every parameter within 1e-9 m)
    CHECK(std::abs(t.limbs[limb].l - x.limbs[limb].l) < 1e-9);
    CHECK((t.limbs[limb].s - x.limbs[limb].s).norm() < 1e-9);
    CHECK((t.limbs[limb].Q - x.limbs[limb].Q).norm() < 1e-9);
    // sigma -> inf: the free fit
    CHECK(std::abs(o.limbs[limb].l - f.limbs[limb].l) < 1e-9);
    CHECK((o.limbs[limb].s - f.limbs[limb].s).norm() < 1e-9);
    CHECK((o.limbs[limb].Q - f.limbs[limb].Q).norm() < 1e-9);
  }
  const auto tension = [](const Calibration& run) {
    bool any = false;
    for (const StageReport& stage : run.result.stages) {
      for (const SubProblemReport& part : stage.parts) {
        for (const PriorOutcome& prior : part.priors) {
          UNSCOPED_INFO(stage.name << " " << part.limb << " " << prior.block << " pull "
                                   << prior.pull << " dev " << prior.deviation[0]);
          any = any || prior.pull > kPriorTension;
        }
      }
    }
    return any;
  };
  CHECK_FALSE(tension(loose_run));
  // The limb planes' offsets d, which the data determine to ~1 um: a prior of 10 um around
  // the nominal, where the data put them ~1 mm away, is in tension; one of 10 mm is not.
  // (The link lengths are a poor example: alone in the planar stage the data hardly tell l
  // from the slider's position, so a 10 um prior on l is no tension but the most of what is
  // known of it.)
  BlockChoices wrong, wide;
  wrong.priors = {{"limb*.d", 1e-5}};
  wide.priors = {{"limb*.d", 1e-2}};
  CHECK(tension(RunWith(start, experiment.identify, wrong)));
  CHECK_FALSE(tension(RunWith(start, experiment.identify, wide)));
}
