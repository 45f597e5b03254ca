// The meter of `pkmcal bench` (app/run_meter.h): wall time, the thread's CPU time, and the
// instruction count where the machine has one.
#include "../../app/run_meter.h"

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdint>
#include <thread>

using pkmcal::app::RunCost;
using pkmcal::app::RunMeter;

namespace {

// `n` additions through a volatile, so that none is optimised away: at least n instructions.
void Work(std::uint64_t n) {
  volatile std::uint64_t sum = 0;
  for (std::uint64_t i = 0; i < n; ++i) sum = sum + i;
}

}  // namespace

TEST_CASE("Run meter: a sleep takes wall time, not CPU time") {
  RunMeter meter;
  meter.Start();
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  const RunCost cost = meter.Stop();
  CHECK(cost.wall_us >= 30000.0);
  CHECK(cost.cpu_us >= 0.0);
  CHECK(cost.cpu_us < 15000.0);  // waking up costs microseconds, not half the sleep
}

TEST_CASE("Run meter: busy work is CPU time, never more than the wall time around it") {
  RunMeter meter;
  for (int k = 0; k < 3; ++k) {
    meter.Start();
    Work(2'000'000);
    const RunCost cost = meter.Stop();
    CHECK(cost.cpu_us > 0.0);
    CHECK(cost.cpu_us <= cost.wall_us);  // the wall interval encloses the CPU one
  }
}

TEST_CASE("Run meter: instructions are counted where the machine can, or it says why not") {
  RunMeter meter;
  if (!meter.counts_instructions()) {
    CHECK(!meter.why_no_instructions().empty());
    meter.Start();
    Work(1000);
    CHECK(!meter.Stop().instructions);
    return;
  }
  CHECK(meter.why_no_instructions().empty());
  meter.Start();
  Work(1'000'000);
  const RunCost small = meter.Stop();
  meter.Start();
  Work(4'000'000);
  const RunCost large = meter.Stop();
  REQUIRE(small.instructions);
  REQUIRE(large.instructions);
  CHECK(*small.instructions >= 1'000'000);
  // Four times the loop: about four times the instructions (the meter's own are few).
  CHECK(*large.instructions > 3 * *small.instructions);
  CHECK(*large.instructions < 5 * *small.instructions);
}
