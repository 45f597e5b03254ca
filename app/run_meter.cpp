#include "run_meter.h"

#include <linux/perf_event.h>
#include <sys/ioctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>

namespace pkmcal::app {
namespace {

std::int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::int64_t ThreadCpuNs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return std::int64_t{t.tv_sec} * 1'000'000'000 + t.tv_nsec;
}

}  // namespace

RunMeter::RunMeter() {
  perf_event_attr attr{};
  attr.size = sizeof attr;
  attr.type = PERF_TYPE_HARDWARE;
  attr.config = PERF_COUNT_HW_INSTRUCTIONS;
  attr.disabled = 1;
  attr.exclude_kernel = 1;
  attr.exclude_hv = 1;
  // This thread (pid 0) on any CPU, no group, no flags.
  const long fd = syscall(SYS_perf_event_open, &attr, 0, -1, -1, 0UL);
  if (fd < 0) {
    why_not_ = std::string("perf_event_open: ") + std::strerror(errno);
    return;
  }
  counter_ = static_cast<int>(fd);
}

RunMeter::~RunMeter() {
  if (counter_ >= 0) close(counter_);
}

void RunMeter::Start() {
  wall_start_ns_ = WallNs();
  cpu_start_ns_ = ThreadCpuNs();
  if (counter_ >= 0) {
    ioctl(counter_, PERF_EVENT_IOC_RESET, 0);
    ioctl(counter_, PERF_EVENT_IOC_ENABLE, 0);
  }
}

RunCost RunMeter::Stop() {
  RunCost cost;
  if (counter_ >= 0) {
    ioctl(counter_, PERF_EVENT_IOC_DISABLE, 0);
    std::uint64_t count = 0;
    if (read(counter_, &count, sizeof count) == static_cast<ssize_t>(sizeof count)) {
      cost.instructions = count;
    } else {
      why_not_ = std::string("reading the instruction counter: ") + std::strerror(errno);
      close(counter_);
      counter_ = -1;
    }
  }
  cost.cpu_us = static_cast<double>(ThreadCpuNs() - cpu_start_ns_) * 1e-3;
  cost.wall_us = static_cast<double>(WallNs() - wall_start_ns_) * 1e-3;
  return cost;
}

}  // namespace pkmcal::app
