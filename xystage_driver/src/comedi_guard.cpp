#include "xystage_driver/comedi_guard.h"

#include <time.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "xystage_params/config_error.h"

namespace xystage_driver {

using xystage_params::require;

double monotonicSeconds() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void GuardConfig::validate() const {
  require(std::isfinite(timeout) && timeout > 0.0, "timeout", "must be > 0 s");
  require(std::isfinite(poll_period) && poll_period > 0.0 && poll_period <= timeout, "poll_period",
          "must be > 0 s and at most the timeout");
  require(std::isfinite(stop_wait) && stop_wait >= 0.0, "stop_wait", "must be >= 0 s");
  for (double v : rest_voltage) require(std::isfinite(v), "rest_voltage", "must be finite");
}

ComediGuard::ComediGuard(const GuardConfig& config, const ComediConfig& comedi)
    : config_(config),
      device_(comedi, /*publish_heartbeat=*/false),
      heartbeat_file_(config.heartbeat_file.empty() ? defaultHeartbeatFile(comedi.device_file) : config.heartbeat_file),
      watch_(config.timeout) {
  config_.validate();
}

bool ComediGuard::open(std::string* why_not) {
  if (!device_.open(why_not)) return false;
  if (!heartbeat_.map(heartbeat_file_, why_not)) {
    device_.close();
    return false;
  }
  return true;
}

HeartbeatWatch::Event ComediGuard::poll(double now) {
  const HeartbeatWatch::Event event = watch_.update(heartbeat_.counter(), heartbeat_.state(), now);
  if (event == HeartbeatWatch::Event::kLost) pending_rest_ = true;
  if (event == HeartbeatWatch::Event::kResumed || event == HeartbeatWatch::Event::kClosed) pending_rest_ = false;
  if (pending_rest_ && device_.write(config_.rest_voltage)) pending_rest_ = false, rest_written_ = true;
  return event;
}

void ComediGuard::run(const std::atomic<bool>& stop, const Log& log) {
  const long period_ns = std::lround(config_.poll_period * 1e9);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  double stop_until = -1.0;
  for (;;) {
    const double now = monotonicSeconds();
    const bool rest_before = rest_written_;
    const HeartbeatWatch::Event event = poll(now);
    char line[256];
    line[0] = '\0';
    if (event == HeartbeatWatch::Event::kArmed) {
      std::snprintf(line, sizeof line, "watching the loop's heartbeat %s (pid %d): rest %.3f / %.3f V after %.3g s of silence",
                    heartbeat_file_.c_str(), heartbeat_.pid(), config_.rest_voltage[0], config_.rest_voltage[1],
                    config_.timeout);
    } else if (event == HeartbeatWatch::Event::kLost) {
      std::snprintf(line, sizeof line, "heartbeat %s silent for %.3f s (loop pid %d gone or stalled): writing the rest voltage %.3f / %.3f V to %s",
                    heartbeat_file_.c_str(), watch_.lastSilence(), heartbeat_.pid(), config_.rest_voltage[0],
                    config_.rest_voltage[1], device_.description().c_str());
    } else if (event == HeartbeatWatch::Event::kResumed) {
      std::snprintf(line, sizeof line, "heartbeat %s resumed: the loop drives the outputs again", heartbeat_file_.c_str());
    } else if (event == HeartbeatWatch::Event::kClosed) {
      std::snprintf(line, sizeof line, "the loop closed the device cleanly; outputs left to its stop ramp");
    }
    if (line[0] && log) log(line);
    if (!rest_before && rest_written_ && log) log("rest voltage written");
    if (stop.load() && stop_until < 0.0) stop_until = now + config_.stop_wait;
    // After a stop request: done when the loop closed cleanly, the rest is written, or stop_wait ran out.
    if (stop_until >= 0.0 && (heartbeat_.state() != HeartbeatState::kRunning || rest_written_ || now >= stop_until)) {
      if (pending_rest_ && log) log("stopping with the rest voltage NOT written: the device refused the write");
      return;
    }
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1000000000L) next.tv_nsec -= 1000000000L, ++next.tv_sec;
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
}

}  // namespace xystage_driver
