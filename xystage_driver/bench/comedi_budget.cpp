#include "comedi_budget.h"

#include <dlfcn.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "bench_pid.h"
#include "xystage_driver/loop_timing.h"
#include "xystage_driver/sample_loop.h"
#ifdef XYSTAGE_HAVE_COMEDI
#include "xystage_driver/comedi_device.h"
#endif

namespace xystage_driver {
namespace {

/// The budget of one cycle, filled on the loop thread, read after the loop stopped.
struct CycleBudget {
  DurationHistogram io, law, rest, cycle;
  std::int64_t cycle_start = 0, read_ns = 0, law_ns = 0;
  std::uint64_t cycles = 0;
};
/// Cycles not counted at the start: the loop thread's real-time setup (mlockall) takes tens of ms, which the fake's
/// wall-time plant catches up with inside the first read.
constexpr std::uint64_t kWarmUpCycles = 2000;

/// The bench's law, timed.
class TimedLaw final : public ControlLaw {
 public:
  explicit TimedLaw(CycleBudget& budget) : budget_(budget) {}
  void starting(const Measurement& m, const AxisArray& last) noexcept override { law_.starting(m, last); }
  void update(const Measurement& m, double period, ControlOutput& out) noexcept override {
    const std::int64_t t0 = monotonicNanoseconds();
    law_.update(m, period, out);
    budget_.law_ns = monotonicNanoseconds() - t0;
  }
  void stopping(const Measurement& m) noexcept override { law_.stopping(m); }

 private:
  CycleBudget& budget_;
  BenchPid law_;
};

/// A device whose read() and write() are timed; the cycle runs from the start of read() to the end of write(),
/// and what is neither I/O nor the law is the safety layer and the loop's bookkeeping.
class TimedDevice final : public Device {
 public:
  TimedDevice(Device& device, CycleBudget& budget) : device_(device), budget_(budget) {}
  bool open(std::string* why_not) override { return device_.open(why_not); }
  void close() noexcept override { device_.close(); }
  bool isOpen() const noexcept override { return device_.isOpen(); }
  std::string description() const override { return device_.description(); }
  const DeviceLimits& limits() const noexcept override { return device_.limits(); }
  const AxisCalibration& calibration(int axis) const noexcept override { return device_.calibration(axis); }
  bool read(DeviceReading& reading) noexcept override {
    budget_.cycle_start = monotonicNanoseconds();
    budget_.law_ns = 0;
    const bool ok = device_.read(reading);
    budget_.read_ns = monotonicNanoseconds() - budget_.cycle_start;
    return ok;
  }
  void setTriggerOutputs(std::uint32_t lines) noexcept override { device_.setTriggerOutputs(lines); }
  bool write(const AxisArray& voltage) noexcept override {
    const std::int64_t t0 = monotonicNanoseconds();
    const bool ok = device_.write(voltage);
    const std::int64_t t1 = monotonicNanoseconds();
    const std::int64_t io = budget_.read_ns + (t1 - t0), cycle = t1 - budget_.cycle_start;
    if (++budget_.cycles <= kWarmUpCycles) return ok;
    budget_.io.add(io * 1e-9);
    budget_.law.add(budget_.law_ns * 1e-9);
    budget_.rest.add((cycle - io - budget_.law_ns) * 1e-9);
    budget_.cycle.add(cycle * 1e-9);
    return ok;
  }
  void elapse(std::uint64_t periods) noexcept override { device_.elapse(periods); }
  ScanSource* scanSource() noexcept override { return device_.scanSource(); }  // hardware timing paces through it

 private:
  Device& device_;
  CycleBudget& budget_;
};

/// The fake's counters (fake_comedi_counters, found only when the fake is preloaded).
struct FakeCounters {
  bool present = false;
  std::uint64_t io_calls = 0, plant_ns = 0, conversions = 0;
};

FakeCounters fakeCounters() {
  using Function = int (*)(std::uint64_t*, std::uint64_t*, std::uint64_t*);
  FakeCounters c;
  auto f = reinterpret_cast<Function>(dlsym(RTLD_DEFAULT, "fake_comedi_counters"));
  c.present = f != nullptr && f(&c.io_calls, &c.plant_ns, &c.conversions) != 0;
  return c;
}

struct StyleRow {
  std::string style;
  int calls_per_read = 0, calls_per_write = 0;
  std::uint64_t cycles = 0, missed = 0;
  double fake_ioctls_per_cycle = -1.0, fake_plant_per_cycle = 0.0, fake_conversions_per_cycle = 0.0;
  const CycleBudget* budget = nullptr;
};

void printBudget(const StyleRow* rows, int n, bool fake) {
  auto us = [](const DurationHistogram& h, double q) { return (q >= 1.0 ? h.max() : h.quantile(q)) * 1e6; };
  std::printf(
      "\n| I/O style | calls per cycle (read + write) | ioctls per cycle (fake) | cycles | missed deadlines "
      "| I/O p50 / p99.9 / max | law p50 / p99.9 / max | safety + loop p50 / p99.9 / max | cycle p50 / p99.9 / max "
      "|\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int i = 0; i < n; ++i) {
    const StyleRow& r = rows[i];
    const CycleBudget& b = *r.budget;
    char fake_calls[32] = "n/a (no fake)";
    if (fake) std::snprintf(fake_calls, sizeof fake_calls, "%.2f", r.fake_ioctls_per_cycle);
    char calls[32];
    if (r.style.find("hardware") != std::string::npos) {
      std::snprintf(calls, sizeof calls, "scan + %d", r.calls_per_write);
    } else {
      std::snprintf(calls, sizeof calls, "%d + %d", r.calls_per_read, r.calls_per_write);
    }
    std::printf("| %s | %s | %s | %llu | %llu |", r.style.c_str(), calls, fake_calls, static_cast<unsigned long long>(r.cycles), static_cast<unsigned long long>(r.missed));
    for (const DurationHistogram* h : {&b.io, &b.law, &b.rest, &b.cycle}) {
      std::printf(" %.1f / %.1f / %.1f us |", us(*h, 0.5), us(*h, 0.999), us(*h, 1.0));
    }
    std::printf("\n");
  }
  if (!fake) return;
  std::printf("\nthe fake's share of the I/O time: its simulated plant");
  for (int i = 0; i < n; ++i) {
    std::printf("%s %s %.1f us per cycle (%.2f conversions)", i ? "," : "", rows[i].style.c_str(),
                rows[i].fake_plant_per_cycle * 1e6, rows[i].fake_conversions_per_cycle);
  }
  std::printf("\n");
}

}  // namespace

void printCheckLine(const char* backend, std::uint64_t cycles, std::uint64_t missed, double latency_p50,
                    double latency_p999, double latency_max, double execution_p999, double execution_max,
                    bool sched_fifo, bool memory_locked, bool hardware_timed) {
  std::printf(
      "check: backend=%s cycles=%llu missed=%llu latency_p50=%.9f latency_p999=%.9f latency_max=%.9f "
      "execution_p999=%.9f execution_max=%.9f sched_fifo=%d memory_locked=%d hardware_timed=%d\n",
      backend, static_cast<unsigned long long>(cycles), static_cast<unsigned long long>(missed), latency_p50,
      latency_p999, latency_max, execution_p999, execution_max, sched_fifo ? 1 : 0, memory_locked ? 1 : 0,
      hardware_timed ? 1 : 0);
}

#ifdef XYSTAGE_HAVE_COMEDI
namespace {
/// The device of one run: comedi/io `io` and comedi/timing `timing` on the bench's device file and period.
ComediConfig runComediConfig(const ComediBudgetOptions& o, const std::string& io, const std::string& timing) {
  ComediConfig config;
  config.device_file = o.device_file;
  config.io = io;
  config.timing = timing;
  config.sample_period = o.period;
  return config;
}

/// The loop of one run: realtime pacing at the bench's period and spin margin, SCHED_FIFO and mlockall asked for
/// unless disabled; timing, not the safety layer: the stuck-sensor check is off.
LoopConfig runLoopConfig(const ComediBudgetOptions& o) {
  LoopConfig config;
  config.sample_period = o.period;
  config.pacing = Pacing::kRealtime;
  config.spin_margin = o.spin_margin;
  config.realtime_priority = o.realtime;
  config.lock_memory = o.realtime;
  config.safety.stuck_samples = 0;
  return config;
}

/// Starts `loop`, the warnings (what the real-time setup was refused) on stderr; false, with the reason there, when
/// it does not start.
bool startLoop(SampleLoop& loop) {
  std::string why;
  std::vector<std::string> warnings;
  if (!loop.start(&why, &warnings)) {
    std::fprintf(stderr, "loop did not start: %s\n", why.c_str());
    return false;
  }
  for (const auto& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return true;
}
}  // namespace

int runComediCheck(const ComediBudgetOptions& o, const std::string& io, const std::string& timing) {
  ComediDevice device(runComediConfig(o, io, timing), /*publish_heartbeat=*/false);
  std::string why;
  if (!device.open(&why)) {
    std::fprintf(stderr, "%s\n", why.c_str());
    return 1;
  }
  static CycleBudget budget;
  TimedDevice timed(device, budget);
  TimedLaw law(budget);
  SampleLoop loop(timed, runLoopConfig(o));
  if (!startLoop(loop)) return 1;
  loop.attachController(&law, &why);
  std::this_thread::sleep_for(std::chrono::duration<double>(o.duration));
  loop.detachController(&law);
  loop.stop();
  const TimingStatistics t = loop.timing();
  const LoopStatistics s = loop.statistics();
  if (s.fault_flags & fault::kSafeState) {
    std::fprintf(stderr, "warning: the loop ended in safe state: %s (%s)\n", describeFaultFlags(s.fault_flags).c_str(),
                 device.takeIoErrorDetail().c_str());
  }
  printCheckLine(("comedi/" + io + "/" + timing).c_str(), s.samples - s.skipped_samples, s.missed_deadlines,
                 t.latency_p50, t.latency_p999, t.latency_max, budget.cycle.quantile(0.999), budget.cycle.max(),
                 t.sched_fifo, t.memory_locked, t.hardware_timed);
  return 0;
}

int runComediBudget(const ComediBudgetOptions& o) {
  std::printf("loop_bench --backend comedi: %s, period %.1f us (%.0f Hz), %.0f s per I/O style, spin margin %.1f us\n",
              o.device_file.c_str(), o.period * 1e6, 1.0 / o.period, o.duration, o.spin_margin * 1e6);
  constexpr int kRuns = 3;
  static CycleBudget budgets[kRuns];  // large (histograms): not on the stack
  StyleRow rows[kRuns];
  const char* styles[kRuns] = {"per_channel", "insn_list", "insn_list"};
  const char* timings[kRuns] = {"software", "software", "hardware"};
  bool fake = false;
  for (int i = 0; i < kRuns; ++i) {
    ComediDevice device(runComediConfig(o, styles[i], timings[i]), /*publish_heartbeat=*/false);
    std::string why;
    if (!device.open(&why)) {
      std::fprintf(stderr, "%s\n(against the fake: LD_PRELOAD=libxystage_fake_comedi.so, see test/fake_comedi)\n",
                   why.c_str());
      return 1;
    }
    CycleBudget& budget = budgets[i];
    TimedDevice timed(device, budget);
    TimedLaw law(budget);
    SampleLoop loop(timed, runLoopConfig(o));
    if (!startLoop(loop)) return 1;
    if (!loop.attachController(&law, &why)) std::fprintf(stderr, "attach failed: %s\n", why.c_str());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the law attached, the loop settled
    const FakeCounters before = fakeCounters();
    const LoopStatistics s0 = loop.statistics();
    std::this_thread::sleep_for(std::chrono::duration<double>(o.duration));
    const FakeCounters after = fakeCounters();
    const LoopStatistics s1 = loop.statistics();
    loop.detachController(&law);
    loop.stop();
    if (s1.fault_flags & fault::kSafeState) {
      std::fprintf(stderr, "warning: %s ended in safe state: %s\n", styles[i], describeFaultFlags(s1.fault_flags).c_str());
    }
    StyleRow& r = rows[i];
    r.style = std::string(styles[i]) + (std::string(timings[i]) == "hardware" ? ", hardware timing" : "");
    r.calls_per_read = device.callsPerRead();
    r.calls_per_write = device.callsPerWrite();
    r.cycles = s1.samples - s0.samples - (s1.skipped_samples - s0.skipped_samples);
    r.missed = s1.missed_deadlines - s0.missed_deadlines;
    r.budget = &budget;
    fake = before.present && after.present;
    if (fake && r.cycles > 0) {
      r.fake_ioctls_per_cycle = double(after.io_calls - before.io_calls) / r.cycles;
      r.fake_plant_per_cycle = (after.plant_ns - before.plant_ns) * 1e-9 / r.cycles;
      r.fake_conversions_per_cycle = double(after.conversions - before.conversions) / r.cycles;
    }
  }
  printBudget(rows, kRuns, fake);
  std::printf(
      "(hardware timing: the read is the scan the board took, \"missed deadlines\" the cycles that found a backlog; "
      "its calls per cycle: poll and a non-blocking read of the device file (no ioctl, not counted), "
      "and the write list)\n");
  return 0;
}
#else
int runComediCheck(const ComediBudgetOptions&, const std::string&, const std::string&) {
  std::fprintf(stderr, "loop_bench was built without comedilib (libcomedi-dev): no comedi backend\n");
  return 1;
}

int runComediBudget(const ComediBudgetOptions&) {
  std::fprintf(stderr, "loop_bench was built without comedilib (libcomedi-dev): no comedi backend\n");
  return 1;
}
#endif

}  // namespace xystage_driver
