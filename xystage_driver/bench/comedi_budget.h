// loop_bench --backend comedi: the cycle budget of the comedi backend (time in I/O, in the law, in the safety
// layer and the loop's own work; per cycle p50 / p99.9 / max) for both I/O styles (insn_list, per_channel) and for
// the insn list with hardware timing, in one run, with the library calls per cycle. Against the fake NI-6221 (LD_PRELOAD) it also prints the ioctls the fake
// counted per cycle and the time its simulated plant took inside them.
#pragma once

#include <cstdint>
#include <string>

namespace xystage_driver {

struct ComediBudgetOptions {
  std::string device_file = "/dev/comedi0";
  double period = 5e-5;       ///< s
  double spin_margin = 3e-5;  ///< s
  double duration = 10.0;     ///< s per I/O style
  bool realtime = true;       ///< SCHED_FIFO and mlockall
};

/// Runs both styles and prints the table; returns the process exit status (1 when the device does not open).
int runComediBudget(const ComediBudgetOptions& options);

/// loop_bench --check --backend comedi: one run with `io` and `timing` (comedi/io, comedi/timing), printed as the
/// one "check:" line stage_rt_check reads (printCheckLine).
int runComediCheck(const ComediBudgetOptions& options, const std::string& io, const std::string& timing);

/// "check: backend=... cycles=N missed=N latency_p50=S latency_p999=S latency_max=S execution_p999=S
/// execution_max=S sched_fifo=0|1 memory_locked=0|1 hardware_timed=0|1" (seconds).
void printCheckLine(const char* backend, std::uint64_t cycles, std::uint64_t missed, double latency_p50,
                    double latency_p999, double latency_max, double execution_p999, double execution_max,
                    bool sched_fifo, bool memory_locked, bool hardware_timed);

}  // namespace xystage_driver
