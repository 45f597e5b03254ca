#include "pkmcal/framework/thread_pool.h"

#include <atomic>
#include <catch2/catch.hpp>
#include <stdexcept>

#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "support/test_machines.h"

using namespace pkmcal;

TEST_CASE("ThreadPool runs every task exactly once, call after call", "[threads]") {
  ThreadPool pool(3);
  for (int round = 0; round < 50; ++round) {
    const int count = 1 + round % 17;
    std::vector<std::atomic<int>> runs(count);
    pool.ParallelFor(count, [&](int k) { runs[k]++; });
    for (int k = 0; k < count; ++k) REQUIRE(runs[k] == 1);
  }
}

TEST_CASE("ThreadPool rethrows a task's exception after the others ran", "[threads]") {
  ThreadPool pool(2);
  std::atomic<int> ran{0};
  CHECK_THROWS_AS(pool.ParallelFor(8,
                                   [&](int k) {
                                     ++ran;
                                     if (k == 3) throw std::runtime_error("task 3");
                                   }),
                  std::runtime_error);
  CHECK(ran == 8);
  pool.ParallelFor(2, [&](int) { ++ran; });  // still usable
  CHECK(ran == 10);
}

TEST_CASE("RunPlan on a pool gives results identical to a serial run, bit for bit", "[threads]") {
  const prs3::Prs3Mechanism nominal(prs3::NominalGeometry(testing::NominalDesign()));
  ExperimentOptions options;
  options.perturb = 1e-3;
  options.noise_sigma = 5e-6;
  const SimulatedExperiment experiment = SimulateExperiment(nominal, options);
  const auto data = std::make_shared<MeasurementSet>(experiment.identify);
  CalibrationOptions refine;
  refine.refine = true;
  const GaussNewtonOptimizer optimizer;
  const Calibration serial = Calibrate(nominal, data, optimizer, refine);
  ThreadPool pool(2);
  PlanRunOptions parallel;
  parallel.pool = &pool;
  parallel.parallel_min_residuals = 0;  // force the pool even for this small problem
  const Calibration threaded = Calibrate(nominal, data, optimizer, refine, parallel);
  for (const std::string& name : serial.result.parameters->Names()) {
    CAPTURE(name);
    CHECK(serial.result.parameters->Get(name).value == threaded.result.parameters->Get(name).value);
  }
  for (size_t s = 0; s < serial.result.stages.size(); ++s) {
    for (size_t p = 0; p < serial.result.stages[s].parts.size(); ++p) {
      CHECK(serial.result.stages[s].parts[p].summary.rms_history ==
            threaded.result.stages[s].parts[p].summary.rms_history);
    }
  }
}
