#include "xystage_driver/loop_timing.h"

#include <alloca.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstring>

namespace xystage_driver {

std::int64_t monotonicNanoseconds() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

std::int64_t DeadlineSleeper::sleepUntil(std::int64_t deadline_ns) const noexcept {
  const std::int64_t sleep_target = deadline_ns - spin_margin_ns_;
  std::int64_t now = monotonicNanoseconds();
  if (now < sleep_target) {
    timespec ts{};
    ts.tv_sec = sleep_target / 1000000000LL;
    ts.tv_nsec = sleep_target % 1000000000LL;
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    now = monotonicNanoseconds();
  }
  while (now < deadline_ns) now = monotonicNanoseconds();
  return now;
}

void DurationHistogram::add(double seconds) noexcept {
  if (!(seconds >= 0.0)) seconds = 0.0;
  const double bin = seconds / kBinWidth;
  const int index = bin >= kBins ? kBins : static_cast<int>(bin);
  bins_[index].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
  // Single writer: load + store is enough and cheaper than a CAS loop.
  sum_.store(sum_.load(std::memory_order_relaxed) + seconds, std::memory_order_relaxed);
  if (seconds > max_.load(std::memory_order_relaxed)) max_.store(seconds, std::memory_order_relaxed);
}

void DurationHistogram::clear() noexcept {
  for (auto& b : bins_) b.store(0, std::memory_order_relaxed);
  count_.store(0, std::memory_order_relaxed);
  sum_.store(0.0, std::memory_order_relaxed);
  max_.store(0.0, std::memory_order_relaxed);
}

double DurationHistogram::mean() const noexcept {
  const std::uint64_t n = count();
  return n == 0 ? 0.0 : sum_.load(std::memory_order_relaxed) / static_cast<double>(n);
}

double DurationHistogram::quantile(double q) const noexcept {
  const std::uint64_t n = count();
  if (n == 0) return 0.0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(n)));
  std::uint64_t seen = 0;
  for (int i = 0; i <= kBins; ++i) {
    seen += bins_[i].load(std::memory_order_relaxed);
    if (seen >= rank && seen > 0) return i == kBins ? max() : (i + 1) * kBinWidth;
  }
  return max();
}

RealtimeSetup requestRealtime(bool sched_fifo, int priority, bool lock_memory, int cpu, std::size_t stack_bytes) {
  RealtimeSetup setup;
  if (sched_fifo) {
    sched_param param{};
    param.sched_priority = priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0) {
      setup.sched_fifo = true;
    } else {
      setup.warnings.push_back(std::string("SCHED_FIFO priority ") + std::to_string(priority) + " refused (" +
                               std::strerror(rc) +
                               "): the loop runs with normal priority; grant rtprio (e.g. /etc/security/limits.conf) "
                               "or CAP_SYS_NICE for real-time scheduling");
    }
  }
  if (lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      setup.memory_locked = true;
    } else {
      setup.warnings.push_back(std::string("mlockall refused (") + std::strerror(errno) +
                               "): page faults may delay the loop; raise memlock limits to allow it");
    }
  }
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (rc != 0)
      setup.warnings.push_back("could not pin the loop to CPU " + std::to_string(cpu) + " (" + std::strerror(rc) + ")");
  }
  if (stack_bytes > 0) {
    // Touch the stack now so that the loop does not page-fault on it later.
    volatile char* stack = static_cast<volatile char*>(alloca(stack_bytes));
    for (std::size_t i = 0; i < stack_bytes; i += 4096) stack[i] = 0;
  }
  return setup;
}

}  // namespace xystage_driver
