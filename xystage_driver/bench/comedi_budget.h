// loop_bench --backend comedi: the cycle budget of the comedi backend (time in I/O, in the law, in the safety
// layer and the loop's own work; per cycle p50 / p99.9 / max) for both I/O styles (insn_list, per_channel) in one
// run, with the library calls per cycle. Against the fake NI-6221 (LD_PRELOAD) it also prints the ioctls the fake
// counted per cycle and the time its simulated plant took inside them.
#pragma once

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

}  // namespace xystage_driver
