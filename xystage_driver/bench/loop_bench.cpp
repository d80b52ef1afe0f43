// loop_bench: measures the 20 kHz loop on this machine (not run by ctest).
//   1. floor:  a bare loop that only waits for the same absolute deadlines, the same way (sleep, then spin)
//   2. loop:   the SampleLoop in real-time pacing with the simulator (every effect on) and a PID law
//   3. lockstep: the same plant + law as fast as possible; samples/s and multiple of real time
//   --drift: instead, loop 2 once per on_missed_deadline policy (skip, contiguous), each for --duration s,
//      printing loop time (index x Ts) against wall time every --interval s (drift = wall - loop)
//   --check: one real-time run of the loop for --duration s (simulator, or --backend comedi with --io/--timing),
//      printed as one "check:" line (stage_rt_check reads it)
//   --backend comedi: instead, the comedi backend's cycle budget for both I/O styles (comedi_budget.h), --duration
//      s each (default 10), on --device (default /dev/comedi0; the fake NI-6221 with LD_PRELOAD)
// Usage: loop_bench [--duration S] [--period S] [--spin-margin S] [--lockstep-samples N] [--no-rt]
//                   [--sleep-only-floor] [--drift [--interval S]] [--backend simulator|comedi [--device FILE]]
// (About 400 lines: the bench's three measurements and the drift run with their tables, a program of its own.)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "xystage_driver/loop_timing.h"
#include "xystage_driver/sample_loop.h"
#include "xystage_driver/simulated_stage.h"
#include "xystage_driver/testing/stepped_loop.h"
#include "bench_pid.h"
#include "comedi_budget.h"

using namespace xystage_driver;

namespace {

class CountingObserver final : public SampleObserver {
 public:
  void onSamples(const Sample* s, std::size_t n, std::uint64_t lost) override {
    count += n;
    lost_reported += lost;
    if (n > 0) last_index = s[n - 1].index;
  }
  std::uint64_t count = 0, lost_reported = 0, last_index = 0;
};

struct Row {
  std::string name;
  std::uint64_t cycles = 0, missed = 0, lost = 0, skipped = 0;
  double drift = 0.0;  // s, wall - loop time at the end (the loop; 0 for the floor)
  double lat50 = 0, lat99 = 0, lat999 = 0, latmax = 0, per50 = 0, per99 = 0, per999 = 0, permax = 0, period_mean = 0;
  double exec999 = 0, exec_max = 0;  // s, read-update-write of one cycle (the loop; exec999 is its max here too)
  bool fifo = false, locked = false;
};

void printRows(const Row* rows, int n) {
  std::printf(
      "\n| loop | cycles | missed deadlines | miss rate | lost samples | latency p50 | p99 | p99.9 | max "
      "| period error p50 | p99 | p99.9 | max | mean period | skipped | drift | SCHED_FIFO | mlockall |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|\n");
  for (int i = 0; i < n; ++i) {
    const Row& r = rows[i];
    std::printf(
        "| %s | %llu | %llu | %.3f %% | %llu | %.1f us | %.1f us | %.1f us | %.1f us | %.1f us | %.1f us | %.1f us "
        "| %.1f us | %.3f us | %llu | %.3f ms | %s | %s |\n",
        r.name.c_str(), static_cast<unsigned long long>(r.cycles), static_cast<unsigned long long>(r.missed),
        r.cycles ? 100.0 * r.missed / r.cycles : 0.0, static_cast<unsigned long long>(r.lost), r.lat50 * 1e6,
        r.lat99 * 1e6, r.lat999 * 1e6, r.latmax * 1e6, r.per50 * 1e6, r.per99 * 1e6, r.per999 * 1e6, r.permax * 1e6,
        r.period_mean * 1e6, static_cast<unsigned long long>(r.skipped), r.drift * 1e3, r.fifo ? "yes" : "no",
        r.locked ? "yes" : "no");
  }
}

/// The bare timing loop: the same deadlines, the same sleeper and the same miss accounting as SampleLoop.
Row runFloor(const char* name, double period, double spin_margin, double duration, bool rt) {
  Row row;
  row.name = name;
  std::thread thread([&] {
    const RealtimeSetup setup = requestRealtime(rt, 80, rt);
    for (const auto& w : setup.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    row.fifo = setup.sched_fifo;
    row.locked = setup.memory_locked;
    static DurationHistogram latency, period_error;
    latency.clear();
    period_error.clear();
    const std::int64_t period_ns = std::llround(period * 1e9);
    const DeadlineSleeper sleeper(std::llround(spin_margin * 1e9));
    std::int64_t deadline = monotonicNanoseconds() + period_ns;
    const std::uint64_t cycles = static_cast<std::uint64_t>(duration / period);
    std::int64_t last_wake = 0;
    double sum = 0;
    std::uint64_t missed = 0;
    for (std::uint64_t k = 0; k < cycles; ++k) {
      const std::int64_t wake = sleeper.sleepUntil(deadline);
      latency.add((wake - deadline) * 1e-9);
      if (last_wake) {
        const double p = (wake - last_wake) * 1e-9;
        period_error.add(std::abs(p - period));
        sum += p;
        row.permax = std::max(row.permax, std::abs(p - period));
      }
      last_wake = wake;
      const std::int64_t done = monotonicNanoseconds();
      deadline += period_ns;
      if (done > deadline) {
        std::uint64_t m = 1;
        if (done > deadline + period_ns) {
          const std::int64_t skip = (done - deadline) / period_ns;
          deadline += skip * period_ns;
          m += skip;
        }
        missed += m;
      }
    }
    row.cycles = cycles;
    row.missed = missed;
    row.period_mean = sum / (cycles - 1);
    row.lat50 = latency.quantile(0.5), row.lat99 = latency.quantile(0.99), row.lat999 = latency.quantile(0.999);
    row.latmax = latency.max();
    row.per50 = period_error.quantile(0.5), row.per99 = period_error.quantile(0.99),
    row.per999 = period_error.quantile(0.999);
  });
  thread.join();
  return row;
}

SimulatorConfig simulatorAt(double period) {
  SimulatorConfig sim;
  sim.sample_period = period;
  return sim;
}

/// The loop both benches run (timing, not the safety layer: the stuck-sensor check is off).
LoopConfig loopConfigAt(double period, Pacing pacing) {
  LoopConfig config;
  config.sample_period = period;
  config.pacing = pacing;
  config.safety.stuck_samples = 0;
  return config;
}

/// Loop time against wall time at one instant of a real-time run.
struct DriftPoint {
  double wall = 0.0;         ///< s since the first observation
  double loop = 0.0;         ///< s, (index - first index) x Ts
  double pacer_drift = 0.0;  ///< s, the pacer's own wall - loop at its latest cycle
  std::uint64_t missed = 0, skipped = 0;
};

/// A simulated stage and its real-time loop with BenchPid attached: what runLoop() and runDrift() measure.
struct RunningLoop {
  RunningLoop(double period, double spin_margin, bool rt, MissedDeadlinePolicy policy)
      : stage(simulatorAt(period)), loop(stage, configFor(period, spin_margin, rt, policy)) {
    stage.open(nullptr);
    loop.addSampleObserver(&observer);
    std::vector<std::string> warnings;
    std::string why;
    if (!loop.start(&why, &warnings)) {
      std::fprintf(stderr, "loop did not start: %s\n", why.c_str());
      std::exit(1);
    }
    for (const auto& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    if (!loop.attachController(&law, &why)) std::fprintf(stderr, "attach failed: %s\n", why.c_str());
  }
  ~RunningLoop() { stop(); }
  void stop() {
    loop.detachController(&law);
    loop.stop();
  }
  static LoopConfig configFor(double period, double spin_margin, bool rt, MissedDeadlinePolicy policy) {
    LoopConfig config = loopConfigAt(period, Pacing::kRealtime);
    config.spin_margin = spin_margin;
    config.realtime_priority = rt;
    config.lock_memory = rt;
    config.on_missed_deadline = policy;
    return config;
  }

  SimulatedStage stage;
  CountingObserver observer;
  BenchPid law;
  SampleLoop loop;  // last: stopped and destroyed before the law, the observer and the stage it uses
};

/// The loop of runLoop() with `policy`, observed from outside every `interval` s for `duration` s: the index
/// of the latest sample (a seqlock, current within a cycle) against this thread's monotonic clock.
std::vector<DriftPoint> runDrift(MissedDeadlinePolicy policy, double period, double spin_margin, double duration,
                                 double interval, bool rt) {
  RunningLoop running(period, spin_margin, rt, policy);
  SampleLoop& loop = running.loop;
  std::vector<DriftPoint> points;
  // The first observation is the origin of both times (clock read, then the latest sample: a tight pair).
  std::uint64_t index0 = 0, missed0 = 0, skipped0 = 0;
  std::int64_t wall0 = 0;
  auto observe = [&] {
    DriftPoint p;
    const std::int64_t now = monotonicNanoseconds();
    const Sample latest = loop.latestSample();
    const LoopStatistics s = loop.statistics();
    if (points.empty()) {
      wall0 = now;
      index0 = latest.index;
      missed0 = s.missed_deadlines;
      skipped0 = s.skipped_samples;
    }
    p.wall = (now - wall0) * 1e-9;
    p.loop = static_cast<double>(latest.index - index0) * period;
    p.pacer_drift = loop.timing().drift;
    p.missed = s.missed_deadlines - missed0;
    p.skipped = s.skipped_samples - skipped0;
    points.push_back(p);
  };
  observe();
  for (double t = interval; t < duration + 0.5 * interval; t += interval) {
    const std::int64_t target = wall0 + static_cast<std::int64_t>(std::min(t, duration) * 1e9);
    DeadlineSleeper(0).sleepUntil(target);
    observe();
  }
  running.stop();
  return points;
}

void printDrift(const std::vector<DriftPoint>& skip, const std::vector<DriftPoint>& contiguous) {
  std::printf(
      "\n| wall time | skip: loop time | drift (wall - loop) | pacer drift | missed | skipped | contiguous: loop "
      "time | drift (wall - loop) | pacer drift | missed |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (std::size_t i = 0; i < std::min(skip.size(), contiguous.size()); ++i) {
    const DriftPoint& a = skip[i];
    const DriftPoint& b = contiguous[i];
    std::printf("| %.3f s | %.6f s | %.3f ms | %.3f ms | %llu | %llu | %.6f s | %.3f ms | %.3f ms | %llu |\n", a.wall,
                a.loop, (a.wall - a.loop) * 1e3, a.pacer_drift * 1e3, static_cast<unsigned long long>(a.missed),
                static_cast<unsigned long long>(a.skipped), b.loop, (b.wall - b.loop) * 1e3, b.pacer_drift * 1e3,
                static_cast<unsigned long long>(b.missed));
  }
  if (skip.empty() || contiguous.empty()) return;
  const DriftPoint& a = skip.back();
  const DriftPoint& b = contiguous.back();
  std::printf(
      "\ndrift after %.0f s: skip %.3f ms (%llu slots skipped, %llu deadlines missed), contiguous %.3f ms "
      "(%llu deadlines missed)\n",
      b.wall, (a.wall - a.loop) * 1e3, static_cast<unsigned long long>(a.skipped),
      static_cast<unsigned long long>(a.missed), (b.wall - b.loop) * 1e3, static_cast<unsigned long long>(b.missed));
}

Row runLoop(double period, double spin_margin, double duration, bool rt) {
  RunningLoop running(period, spin_margin, rt, LoopConfig{}.on_missed_deadline);
  SampleLoop& loop = running.loop;
  const CountingObserver& observer = running.observer;
  std::this_thread::sleep_for(std::chrono::duration<double>(duration));
  running.stop();
  const TimingStatistics t = loop.timing();
  const LoopStatistics s = loop.statistics();
  Row row;
  row.name = "loop: simulator + PID";
  row.cycles = s.samples;
  row.missed = s.missed_deadlines;
  row.lost = s.lost_samples;
  row.lat50 = t.latency_p50, row.lat99 = t.latency_p99, row.lat999 = t.latency_p999, row.latmax = t.latency_max;
  row.per50 = t.period_error_p50, row.per99 = t.period_error_p99, row.per999 = t.period_error_p999;
  row.permax = t.period_error_max;
  row.period_mean = t.period_mean;
  row.fifo = t.sched_fifo, row.locked = t.memory_locked;
  row.skipped = s.skipped_samples;
  row.drift = t.drift;
  row.exec999 = row.exec_max = t.execution_max;
  if (observer.count + observer.lost_reported + s.skipped_samples != s.samples) {
    std::fprintf(stderr, "error: observer saw %llu + %llu lost + %llu skipped of %llu samples\n",
                 static_cast<unsigned long long>(observer.count), static_cast<unsigned long long>(observer.lost_reported),
                 static_cast<unsigned long long>(s.skipped_samples), static_cast<unsigned long long>(s.samples));
  }
  if (s.fault_flags & fault::kSafeState)
    std::fprintf(stderr, "warning: loop ended in safe state: %s\n", describeFaultFlags(s.fault_flags).c_str());
  return row;
}

void runLockstep(double period, std::uint64_t samples) {
  SimulatedStage stage(simulatorAt(period));
  stage.open(nullptr);
  const LoopConfig config = loopConfigAt(period, Pacing::kLockstep);
  SampleLoop loop(stage, config);
  CountingObserver observer;
  loop.addSampleObserver(&observer);
  BenchPid law;
  std::string why;
  loop.start(&why);
  loop.attachController(&law, &why);
  const std::uint64_t first = loop.statistics().samples;
  const std::int64_t t0 = monotonicNanoseconds();
  loop.waitForSamples(first + samples, 3600.0);
  const std::int64_t t1 = monotonicNanoseconds();
  const std::uint64_t run = loop.statistics().samples - first;
  loop.detachController(&law);
  loop.stop();
  const double wall = (t1 - t0) * 1e-9;
  std::printf("\n| lockstep: simulator + PID | samples | wall time | samples/s | multiple of real time | lost |\n");
  std::printf("|---|---:|---:|---:|---:|---:|\n");
  std::printf("| unbounded speed | %llu | %.3f s | %.0f | %.1fx | %llu |\n", static_cast<unsigned long long>(run), wall,
              run / wall, run * period / wall, static_cast<unsigned long long>(loop.statistics().lost_samples));
  // The LoopCore stepped on the calling thread: no hand-off waits, the plant + law cost alone.
  SimulatedStage stage2(simulatorAt(period));
  stage2.open(nullptr);
  SteppedLoop loop2(stage2, loopConfigAt(period, Pacing::kLockstep));
  loop2.start(&why);
  loop2.attachController(&law, &why);
  const std::int64_t m0 = monotonicNanoseconds();
  loop2.runSamples(samples);
  const double mwall = (monotonicNanoseconds() - m0) * 1e-9;
  loop2.detachController(&law);
  loop2.stop();
  std::printf("| manual (caller's thread) | %llu | %.3f s | %.0f | %.1fx | 0 |\n",
              static_cast<unsigned long long>(samples), mwall, samples / mwall, samples * period / mwall);
}

}  // namespace

int main(int argc, char** argv) {
  double duration = 60.0, period = 5e-5, spin_margin = 30e-6;
  std::uint64_t lockstep_samples = 2000000;
  double interval = 10.0;
  bool rt = true, sleep_only_floor = false, drift = false, duration_given = false;
  std::string backend = "simulator", device_file = "/dev/comedi0", io = "insn_list", timing = "software";
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&] {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return std::string(argv[++i]);
    };
    if (a == "--duration")
      duration = std::stod(value()), duration_given = true;
    else if (a == "--backend")
      backend = value();
    else if (a == "--device")
      device_file = value();
    else if (a == "--check")
      check = true;
    else if (a == "--io")
      io = value();
    else if (a == "--timing")
      timing = value();
    else if (a == "--period")
      period = std::stod(value());
    else if (a == "--spin-margin")
      spin_margin = std::stod(value());
    else if (a == "--lockstep-samples")
      lockstep_samples = std::stoull(value());
    else if (a == "--no-rt")
      rt = false;
    else if (a == "--sleep-only-floor")
      sleep_only_floor = true;
    else if (a == "--drift")
      drift = true;
    else if (a == "--interval")
      interval = std::stod(value());
    else {
      std::fprintf(stderr,
                   "usage: loop_bench [--duration S] [--period S] [--spin-margin S] [--lockstep-samples N] "
                   "[--no-rt] [--sleep-only-floor] [--drift [--interval S]] [--backend simulator|comedi "
                   "[--device FILE]] [--check [--io insn_list|per_channel] [--timing software|hardware]]\n");
      return 2;
    }
  }
  if (!(duration > 0) || !(period > 0) || spin_margin < 0 || spin_margin >= period || !(interval > 0)) {
    std::fprintf(stderr, "need duration > 0, period > 0, interval > 0 and 0 <= spin margin < period\n");
    return 2;
  }
  if (backend != "simulator" && backend != "comedi") {
    std::fprintf(stderr, "--backend must be 'simulator' or 'comedi', got '%s'\n", backend.c_str());
    return 2;
  }
  if (check && backend == "simulator") {
    const Row row = runLoop(period, spin_margin, duration, rt);
    printCheckLine("simulator", row.cycles - row.skipped, row.missed, row.lat50, row.lat999, row.latmax,
                   row.exec999, row.exec_max, row.fifo, row.locked, false);
    return 0;
  }
  if (backend == "comedi") {
    ComediBudgetOptions options;
    options.device_file = device_file;
    options.period = period;
    options.spin_margin = spin_margin;
    options.duration = duration_given ? duration : 10.0;
    options.realtime = rt;
    if (check) return runComediCheck(options, io, timing);
    return runComediBudget(options);
  }
  if (drift) {
    std::printf("loop_bench --drift: period %.1f us (%.0f Hz), %.0f s per policy, spin margin %.1f us, every %.1f s\n",
                period * 1e6, 1.0 / period, duration, spin_margin * 1e6, interval);
    const auto skip = runDrift(MissedDeadlinePolicy::kSkip, period, spin_margin, duration, interval, rt);
    const auto contiguous = runDrift(MissedDeadlinePolicy::kContiguous, period, spin_margin, duration, interval, rt);
    printDrift(skip, contiguous);
    return 0;
  }
  std::printf("loop_bench: period %.1f us (%.0f Hz), %.0f s per real-time run, spin margin %.1f us\n", period * 1e6,
              1.0 / period, duration, spin_margin * 1e6);
  Row rows[3];
  int n = 0;
  rows[n++] = runFloor("floor: bare wait (sleep + spin)", period, spin_margin, duration, rt);
  if (sleep_only_floor) rows[n++] = runFloor("floor: bare clock_nanosleep only", period, 0.0, duration, rt);
  rows[n++] = runLoop(period, spin_margin, duration, rt);
  printRows(rows, n);
  const Row& floor = rows[0];
  const Row& loop = rows[n - 1];
  const double floor_miss = floor.cycles ? double(floor.missed) / floor.cycles : 0.0;
  const double loop_miss = loop.cycles ? double(loop.missed) / loop.cycles : 0.0;
  std::printf("\nloop / floor: miss rate %.2fx, p99.9 latency %.2fx (criterion: both <= 2x)\n",
              floor_miss > 0 ? loop_miss / floor_miss : (loop_miss > 0 ? INFINITY : 1.0),
              floor.lat999 > 0 ? loop.lat999 / floor.lat999 : 1.0);
  runLockstep(period, lockstep_samples);
  return 0;
}
