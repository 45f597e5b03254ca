#pragma once
// What one run of a piece of code costs, as `pkmcal bench` reports it: wall time, the CPU
// time of the calling thread, and, where the machine counts them, the user-space instructions
// the calling thread executed (Linux perf_event_open, PERF_COUNT_HW_INSTRUCTIONS).

#include <cstdint>
#include <optional>
#include <string>

namespace pkmcal::app {

struct RunCost {
  double wall_us = 0.0;  ///< elapsed (steady clock)
  double cpu_us = 0.0;   ///< the calling thread's CPU time (CLOCK_THREAD_CPUTIME_ID)
  std::optional<std::uint64_t> instructions;  ///< user space, the calling thread; if counted
};

/// Measures runs of code on the thread that created it (the instruction counter and the CPU
/// clock are that thread's): Start(), the code, Stop(). The wall interval encloses the CPU
/// one, which encloses the counted one. A machine without a usable instruction counter (a
/// virtual machine without a virtual PMU, perf_event_paranoid above 2, a seccomp filter) is
/// no error: the runs then have no instruction count and why_no_instructions() says why.
class RunMeter {
 public:
  RunMeter();
  ~RunMeter();
  RunMeter(const RunMeter&) = delete;
  RunMeter& operator=(const RunMeter&) = delete;

  bool counts_instructions() const { return counter_ >= 0; }
  /// Why instructions are not counted ("" when they are).
  const std::string& why_no_instructions() const { return why_not_; }

  void Start();
  RunCost Stop();

 private:
  int counter_ = -1;  // the perf event's file descriptor
  std::string why_not_;
  std::int64_t wall_start_ns_ = 0, cpu_start_ns_ = 0;
};

}  // namespace pkmcal::app
