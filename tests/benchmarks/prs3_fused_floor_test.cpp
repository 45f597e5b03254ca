// pkmcal's staged 3-PRS calibration against the fused floor (prs3_fused_floor.h): the same
// parameters to 1e-13 (in CI: a second method for the seed's two steps and the refinement),
// and, hidden from ctest, the cost of each measured in one run (docs/benchmarks.md, "Against
// the fused floor"):
//   pkmcal_floor_tests "[!benchmark]"       Catch2's wall-clock benchmarks
//   pkmcal_floor_tests "[.floor-cpu]"       thread CPU time, interleaved, median of rounds
//   valgrind --tool=callgrind pkmcal_floor_tests "[.floor-once]"   instructions of one run each
// (scripts/fused-floor.sh runs the last two and prints the table)
#include "benchmarks/prs3_fused_floor.h"

#include <time.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/model_file.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/mechanisms/prs3/prs3_calibration.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"

using namespace pkmcal;

namespace {

struct Experiment {
  prs3::Prs3Geometry nominal;
  std::shared_ptr<const MeasurementSet> rows;
};

// The 216-pose experiment's 108 identification rows and the nominal 3-PRS.
const Experiment& TheExperiment() {
  static const Experiment experiment = [] {
    const ModelFile model = ModelFile::Read(PKMCAL_EXAMPLE_DATA "/nominal.json");
    Experiment e;
    e.nominal = prs3::NominalGeometry(prs3::ReadDesign(model.nominal()));
    e.rows = std::make_shared<const MeasurementSet>(
        ReadMeasurementCsv(PKMCAL_EXAMPLE_DATA "/identify.csv", 3));
    return e;
  }();
  return experiment;
}

prs3::Prs3Geometry PkmcalCalibration(const Experiment& e, bool refine, int* iterations = nullptr) {
  const prs3::Prs3Mechanism machine(e.nominal);
  CalibrationOptions options;
  options.refine = refine;
  const Calibration calibration = Calibrate(machine, e.rows, GaussNewtonOptimizer(), options);
  if (iterations) {
    *iterations = 0;
    for (const StageReport& stage : calibration.result.stages) {
      for (const SubProblemReport& part : stage.parts) {
        *iterations += part.summary.iterations;
        if (std::getenv("PKMCAL_FLOOR_DEBUG")) {
          std::printf("%s %d: %d updates, rms", stage.name.c_str(), part.limb,
                      part.summary.iterations);
          for (double rms : part.summary.rms_history) std::printf(" %.17g", rms);
          std::printf("\n");
        }
      }
    }
  }
  return prs3::GeometryFromParameters(*calibration.result.parameters);
}

double LargestDifference(const prs3::Prs3Geometry& a, const prs3::Prs3Geometry& b) {
  double largest = 0.0;
  for (int i = 0; i < 3; ++i) {
    const prs3::Prs3Limb &x = a.limbs[i], &y = b.limbs[i];
    largest =
        std::max({largest, (x.n - y.n).lpNorm<Eigen::Infinity>(), std::abs(x.d - y.d),
                  (x.s - y.s).lpNorm<Eigen::Infinity>(), (x.Q - y.Q).lpNorm<Eigen::Infinity>(),
                  (x.qhat - y.qhat).lpNorm<Eigen::Infinity>(), std::abs(x.l - y.l)});
  }
  return largest;
}

double ThreadCpuMicroseconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e6 * static_cast<double>(t.tv_sec) + 1e-3 * static_cast<double>(t.tv_nsec);
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace

TEST_CASE("The fused floor reaches pkmcal's parameters to 1e-13", "[fused-floor]") {
  const Experiment& e = TheExperiment();
  REQUIRE(e.rows->rows.size() == 108);
  for (const bool refine : {false, true}) {
    CAPTURE(refine);
    const floor::FusedResult fused = floor::FusedCalibration(e.nominal, *e.rows, refine);
    CHECK(fused.converged);
    if (std::getenv("PKMCAL_FLOOR_DEBUG")) {
      for (int k = 0; k < 9; ++k) std::printf("floor %d: %d updates\n", k, fused.updates[k]);
    }
    int iterations = 0;
    const prs3::Prs3Geometry pkmcal = PkmcalCalibration(e, refine, &iterations);
    // The same steps: as many Gauss-Newton updates over all limbs and stages.
    CHECK(fused.iterations == iterations);
    const double difference = LargestDifference(fused.geometry, pkmcal);
    INFO("largest difference " << std::scientific << difference);
    CHECK(difference < 1e-13);
    // Not a trivial agreement: the calibration moved every limb well away from the nominal.
    CHECK(LargestDifference(fused.geometry, e.nominal) > 1e-4);
  }
}

TEST_CASE("Fused floor benchmarks", "[!benchmark]") {
  const Experiment& e = TheExperiment();
  BENCHMARK("fused floor: two steps") {
    return floor::FusedCalibration(e.nominal, *e.rows, false);
  };
  BENCHMARK("pkmcal: two steps (--seed-only)") { return PkmcalCalibration(e, false); };
  BENCHMARK("fused floor: two steps + refinement") {
    return floor::FusedCalibration(e.nominal, *e.rows, true);
  };
  BENCHMARK("pkmcal: two steps + refinement (default plan)") { return PkmcalCalibration(e, true); };
}

// One measured run of each, after one run of each untimed (first-call costs: page faults,
// lazily built tables): callgrind's inclusive count of each Measured* function is one
// calibration's instructions, all four from one run (scripts/fused-floor.sh).
namespace {
__attribute__((noinline)) bool MeasuredFloorTwoSteps(const Experiment& e) {
  return floor::FusedCalibration(e.nominal, *e.rows, false).converged;
}
__attribute__((noinline)) bool MeasuredPkmcalTwoSteps(const Experiment& e) {
  return std::isfinite(PkmcalCalibration(e, false).limbs[0].l);
}
__attribute__((noinline)) bool MeasuredFloorDefaultPlan(const Experiment& e) {
  return floor::FusedCalibration(e.nominal, *e.rows, true).converged;
}
__attribute__((noinline)) bool MeasuredPkmcalDefaultPlan(const Experiment& e) {
  return std::isfinite(PkmcalCalibration(e, true).limbs[0].l);
}
}  // namespace

TEST_CASE("Fused floor: one run of each, for callgrind", "[.floor-once]") {
  const Experiment& e = TheExperiment();
  for (const bool refine : {false, true}) {  // untimed
    CHECK(floor::FusedCalibration(e.nominal, *e.rows, refine).converged);
    CHECK(std::isfinite(PkmcalCalibration(e, refine).limbs[0].l));
  }
  CHECK(MeasuredFloorTwoSteps(e));
  CHECK(MeasuredPkmcalTwoSteps(e));
  CHECK(MeasuredFloorDefaultPlan(e));
  CHECK(MeasuredPkmcalDefaultPlan(e));
}

TEST_CASE("Fused floor: thread CPU time, interleaved", "[.floor-cpu]") {
  const Experiment& e = TheExperiment();
  constexpr int kRounds = 2001;
  std::vector<double> times[4];
  for (int round = -20; round < kRounds; ++round) {  // 20 untimed rounds first
    for (int c = 0; c < 4; ++c) {
      const int which = (c + round + 40) % 4;  // rotate the order round by round
      const double begin = ThreadCpuMicroseconds();
      if (which % 2 == 0) {
        const floor::FusedResult fused = floor::FusedCalibration(e.nominal, *e.rows, which == 2);
        REQUIRE(fused.converged);
      } else {
        const prs3::Prs3Geometry g = PkmcalCalibration(e, which == 3);
        REQUIRE(std::isfinite(g.limbs[0].l));
      }
      const double elapsed = ThreadCpuMicroseconds() - begin;
      if (round >= 0) times[which].push_back(elapsed);
    }
  }
  const double floor2 = Median(times[0]), pkmcal2 = Median(times[1]);
  const double floor3 = Median(times[2]), pkmcal3 = Median(times[3]);
  std::printf("median thread CPU time over %d interleaved rounds [us]\n", kRounds);
  std::printf("two steps:        floor %.1f, pkmcal %.1f (%.2fx)\n", floor2, pkmcal2,
              pkmcal2 / floor2);
  std::printf("two steps+refine: floor %.1f, pkmcal %.1f (%.2fx)\n", floor3, pkmcal3,
              pkmcal3 / floor3);
}
