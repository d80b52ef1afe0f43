// The comedi guard: a separate small process beside the nodelet manager that
// watches the sample loop's heartbeat (heartbeat.h) and, when it stops for `timeout`, opens the DAQ itself and
// writes the rest voltage to the amplifier outputs. A kill -9 of the manager, a crashed or deadlocked loop
// thread: without it the NI-6221 holds its last output, the piezo stays loaded. It cannot help when the
// machine itself hangs (docs: xystage_driver/README.md, "The guard"). ROS-free; comedi_guard_main.cpp reads
// the driver's parameters and runs it.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "xystage_driver/comedi_device.h"
#include "xystage_driver/heartbeat.h"

namespace xystage_driver {

struct GuardConfig {
  double timeout = 0.1;                  ///< s of heartbeat silence that means the loop is gone
  double poll_period = 1.0e-3;           ///< s between polls
  double stop_wait = 2.0;                ///< s the guard keeps watching after it is asked to stop (SIGINT)
  AxisArray rest_voltage{0.0, 0.0};      ///< V (amplifier input) written on a loss: the driver's stop/rest_voltage
  std::string heartbeat_file;            ///< "" = defaultHeartbeatFile(comedi.device_file)
  /// Throws xystage_params::ConfigError naming the field.
  void validate() const;
};

class ComediGuard {
 public:
  using Log = std::function<void(const std::string&)>;
  /// Throws std::invalid_argument for an invalid configuration.
  ComediGuard(const GuardConfig& config, const ComediConfig& comedi);

  /// Opens the device (its own handle, same subdevices, ranges and calibration as the driver's; no heartbeat)
  /// and maps the heartbeat file. False and why (naming the device file) otherwise.
  bool open(std::string* why_not);
  /// One poll at wall time `now` (s, any monotonic origin). On a loss writes the rest voltage (and retries
  /// each poll until a write succeeds). Returns the watch's event.
  HeartbeatWatch::Event poll(double now);
  /// Polls every poll_period until `stop` is set, then keeps watching for stop_wait s (roslaunch stops the
  /// guard together with a dead manager: a loss within that time still gets the rest voltage). Logs events.
  void run(const std::atomic<bool>& stop, const Log& log);

  bool restWritten() const { return rest_written_; }
  const GuardConfig& config() const { return config_; }
  std::string heartbeatFile() const { return heartbeat_file_; }

 private:
  GuardConfig config_;
  ComediDevice device_;
  std::string heartbeat_file_;
  HeartbeatMapping heartbeat_;
  HeartbeatWatch watch_;
  bool pending_rest_ = false, rest_written_ = false;
};

/// CLOCK_MONOTONIC in s.
double monotonicSeconds();

}  // namespace xystage_driver
