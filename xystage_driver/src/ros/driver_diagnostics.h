// The driver's /diagnostics: one "sample loop" status every publish/diagnostic_period s (wall clock), with the
// loop's rate, statistics, safety counters and timing, the exposure, the network exposure of this process's
// ports (one WARN at start-up when another host can reach them), and what the loss handlers report. It
// also logs each entry into the safe state once, naming the device's account of a DEVICE_ERROR.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/wall_timer.h>

#include "controller_loss_handler.h"
#include "driver_commands.h"
#include "master_loss_handler.h"
#include "xystage_driver/device.h"
#include "xystage_driver/loop_config.h"
#include "xystage_driver/network_exposure.h"
#include "xystage_driver/sample_loop.h"

namespace xystage_driver {

/// What the diagnostics read; every pointer may be null (not started, or not configured at all).
struct DiagnosedParts {
  std::string backend;
  LoopConfig loop_config;
  std::shared_ptr<Device> device;
  std::shared_ptr<SampleLoop> loop;
  const ControllerLossHandler* controller = nullptr;
  const MasterLossHandler* master = nullptr;
  const DriverCommands* commands = nullptr;
};

class DriverDiagnostics {
 public:
  /// Starts publishing, hardware id `hardware_id` ("unconfigured" when the device could not be opened).
  DriverDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& who, const std::string& hardware_id,
                    double period, DiagnosedParts parts);

  /// From now on the status is ERROR "not started: <why>" (any thread).
  void notStarted(const std::string& why);
  void stop() { timer_.stop(); }

 private:
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);
  /// The summary line: safe state, lost controller, lost samples, missed deadlines, or running.
  void summarize(diagnostic_updater::DiagnosticStatusWrapper& status, const LoopStatistics& stats,
                 std::uint64_t new_lost, std::uint64_t new_misses) const;
  void addTiming(diagnostic_updater::DiagnosticStatusWrapper& status) const;
  void logSafeStateEntry(const LoopStatistics& stats, const SafetyCounters& safety);
  /// Re-checks the exposure, publishes the line when it changed; returns it.
  const std::string& updateExposure();

  std::string who_;
  DiagnosedParts parts_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  NetworkExposureCheck exposure_;  ///< who can reach this process's ports: logged at start, re-read per status
  /// ~network_exposure (std_msgs/String, latched): the exposure line whenever it changes, so that a client
  /// (stage_client status) reads it on connecting instead of waiting for the next /diagnostics
  ros::Publisher exposure_pub_;
  std::string exposure_line_;
  ros::WallTimer timer_;
  mutable std::mutex error_mutex_;
  std::string startup_error_;  ///< guarded by error_mutex_
  ros::WallTime last_wall_;
  std::uint64_t last_samples_ = 0, last_misses_ = 0, last_lost_ = 0;
  std::uint64_t reported_safe_entries_ = 0;  ///< SafetyCounters::faults when the safe state was last logged
};

}  // namespace xystage_driver
