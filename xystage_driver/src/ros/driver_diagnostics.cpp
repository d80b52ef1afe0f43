#include "driver_diagnostics.h"

#include <ctime>
#include <utility>

#include <ros/connection_manager.h>
#include <ros/console.h>
#include <ros/this_node.h>
#include <ros/xmlrpc_manager.h>
#include <std_msgs/String.h>

namespace xystage_driver {

DriverDiagnostics::DriverDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& who,
                                     const std::string& hardware_id, double period, DiagnosedParts parts)
    : who_(who),
      parts_(std::move(parts)),
      exposure_(ros::this_node::getName(), ros::XMLRPCManager::instance()->getServerPort(),
                ros::ConnectionManager::instance()->getTCPPort()) {
  updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, who_);
  updater_->setHardwareID(hardware_id);
  updater_->add("sample loop", this, &DriverDiagnostics::diagnose);
  exposure_pub_ = pnh.advertise<std_msgs::String>("network_exposure", 1, /*latch=*/true);
  const NetworkExposure found = exposure_.check();
  exposure_line_ = found.line;
  std_msgs::String line;
  line.data = found.line;
  exposure_pub_.publish(line);
  if (found.exposed) {
    ROS_WARN("%s", found.line.c_str());  // another host can reach this process: docs/security.md
  } else {
    ROS_INFO("%s", found.line.c_str());
  }
  last_wall_ = ros::WallTime::now();
  timer_ = nh.createWallTimer(ros::WallDuration(period), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
}

const std::string& DriverDiagnostics::updateExposure() {
  const std::string line = exposure_.check().line;
  if (line != exposure_line_) {
    exposure_line_ = line;
    std_msgs::String message;
    message.data = line;
    exposure_pub_.publish(message);
  }
  return exposure_line_;
}

void DriverDiagnostics::notStarted(const std::string& why) {
  const std::lock_guard<std::mutex> lock(error_mutex_);
  startup_error_ = why;
}

void DriverDiagnostics::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  status.add("network exposure", updateExposure());  // re-read: stage_firewall may have run since
  std::string startup_error;
  {
    const std::lock_guard<std::mutex> lock(error_mutex_);
    startup_error = startup_error_;
  }
  SampleLoop* loop = parts_.loop.get();
  if (!loop || !startup_error.empty()) {
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "not started: " + startup_error);
    return;
  }
  if (!loop->running()) {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "waiting for a subscriber on samples to start the lockstep loop");
    return;
  }
  const LoopStatistics stats = loop->statistics();
  const SafetyCounters safety = loop->safetyCounters();
  const ros::WallTime now = ros::WallTime::now();
  const double wall = (now - last_wall_).toSec();
  const double rate = wall > 0.0 ? (stats.samples - last_samples_) / wall : 0.0;
  const std::uint64_t new_misses = stats.missed_deadlines - last_misses_;
  const std::uint64_t new_lost = stats.lost_samples - last_lost_;
  last_wall_ = now;
  last_samples_ = stats.samples;
  last_misses_ = stats.missed_deadlines;
  last_lost_ = stats.lost_samples;

  logSafeStateEntry(stats, safety);
  if (parts_.master) parts_.master->addStatus(status);
  summarize(status, stats, new_lost, new_misses);
  if (status.level == diagnostic_msgs::DiagnosticStatus::OK && loop->paused()) {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "paused: nothing asks for loop time (lockstep_idle pause)");
  }
  status.add("backend", parts_.backend);
  status.add("pacing", pacingName(parts_.loop_config.pacing));
  if (parts_.loop_config.pacing == Pacing::kLockstep) {
    status.add("lockstep idle", lockstepIdleName(parts_.loop_config.lockstep_idle));
    status.add("paused (nothing asks for loop time)", loop->paused());
  }
  status.add("sample rate (Hz, measured, wall clock)", rate);
  status.add("sample period (s, nominal)", stats.sample_period);
  status.add("samples", stats.samples);
  status.add("loop time (s)", stats.time);
  status.add("missed deadlines", stats.missed_deadlines);
  status.add("lost samples", stats.lost_samples);
  status.add("skipped samples", stats.skipped_samples);
  status.add("fault flags", describeFaultFlags(stats.fault_flags));
  status.add("saturated samples x", safety.saturated[kAxisX]);
  status.add("saturated samples y", safety.saturated[kAxisY]);
  status.add("slew-limited samples", safety.slew_limited);
  status.add("safe-state entries", safety.faults);
  status.add("e-stop", stats.fault_flags & fault::kEStop ? "ESTOP latched (reset refused while the input is asserted)"
                                                         : "not latched");
  status.add("e-stop action", estopActionName(parts_.loop_config.safety.estop_action));
  status.add("control law attached", loop->controllerAttached());
  const DriverCommands* commands = parts_.commands;
  status.add("open-loop commands", commands && commands->openLoopEnabled() ? "enabled" : "refused");
  status.add("refused voltage commands", commands ? commands->refusedCommands() : 0);
  status.add("fault injection", commands && commands->faultInjectionEnabled() ? "advertised" : "off");
  if (parts_.loop_config.pacing == Pacing::kRealtime) addTiming(status);
}

void DriverDiagnostics::logSafeStateEntry(const LoopStatistics& stats, const SafetyCounters& safety) {
  const bool safe = (stats.fault_flags & fault::kSafeState) != 0;
  // Each entry into the safe state is logged once (the loop counts them): also one that came after a reset
  // between two of these 1 s ticks, which an edge of the SAFE_STATE flag would not show.
  if (safe && safety.faults != reported_safe_entries_) {
    // a device error names its channel (the backend's account, e.g. comedi's subdevice and channel)
    const std::string detail =
        (stats.fault_flags & fault::kDeviceError) && parts_.device ? parts_.device->takeIoErrorDetail() : "";
    const std::string suffix = detail.empty() ? "" : ": " + detail;
    ROS_ERROR_NAMED(who_, "%s: loop entered its safe state (%s)%s; output held; call %s/reset_fault to recover",
                    who_.c_str(), describeFaultFlags(stats.fault_flags).c_str(), suffix.c_str(), who_.c_str());
  }
  if (safe) reported_safe_entries_ = safety.faults;
}

void DriverDiagnostics::summarize(diagnostic_updater::DiagnosticStatusWrapper& status, const LoopStatistics& stats,
                                  std::uint64_t new_lost, std::uint64_t new_misses) const {
  const ControllerLossHandler* controller = parts_.controller;
  if (stats.fault_flags & fault::kSafeState) {
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "safe state: " + describeFaultFlags(stats.fault_flags));
  } else if (controller && controller->lost()) {
    char since[64];
    const std::time_t t = static_cast<std::time_t>(controller->lostSinceWall());
    std::strftime(since, sizeof since, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                   std::string("no control law attached since ") + since + " (controller gone); output " +
                       (controller->rampsToRest() ? "ramped to rest" : "held"));
  } else if (new_lost > 0) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, std::to_string(new_lost) + " samples lost in the hand-off");
  } else if (new_misses > 0) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, std::to_string(new_misses) + " deadlines missed");
  } else {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "running");
  }
}

void DriverDiagnostics::addTiming(diagnostic_updater::DiagnosticStatusWrapper& status) const {
  const TimingStatistics timing = parts_.loop->timing();
  status.add("period mean (s)", timing.period_mean);
  status.add("period jitter (s, std)", timing.period_jitter);
  status.add("period error max (s)", timing.period_error_max);
  status.add("wake-up latency p50 (s)", timing.latency_p50);
  status.add("wake-up latency p99 (s)", timing.latency_p99);
  status.add("wake-up latency max (s)", timing.latency_max);
  status.add("cycle execution max (s)", timing.execution_max);
  status.add("on missed deadline", missedDeadlinePolicyName(parts_.loop_config.on_missed_deadline));
  status.add("drift, wall time - loop time (s)", timing.drift);
  status.add("SCHED_FIFO", timing.sched_fifo);
  status.add("memory locked", timing.memory_locked);
  status.add("sampling", timing.hardware_timed ? "hardware (the board's scan clock)" : "software (the OS clock)");
  if (timing.hardware_timed) {
    status.add("scans behind at the latest cycle", timing.scans_behind);
    status.add("scans behind max", timing.scans_behind_max);
    status.add("backlog events (late cycles)", timing.backlog_events);
    status.add("acquisition failed", timing.acquisition_failed);
  }
}

}  // namespace xystage_driver
