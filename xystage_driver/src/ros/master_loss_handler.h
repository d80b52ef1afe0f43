// A lost ROS master (killed, restarted, unreachable): MASTER_LOST latched, the loop holds in its safe state;
// back with our registration: the stack stays (reset_fault clears the hold); not back within
// ~master_loss/shutdown_after: outputs to rest and the process ends with exit status 3 (roscpp cannot
// re-register with a restarted master: docs/reliability.md). MasterWatch decides, RosMasterChecker probes
// the master on its own thread; this class turns the decisions into the loop's latch, logs and the exit.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <diagnostic_updater/DiagnosticStatusWrapper.h>

#include "xystage_driver/master_watch.h"
#include "xystage_driver/ros/ros_master_checker.h"
#include "xystage_driver/sample_loop.h"

namespace xystage_driver {

class MasterLossHandler {
 public:
  static constexpr int kExitStatus = 3;  ///< the manager's exit status after a lost master (docs/reliability.md)

  /// Starts probing the master. `stop_loop` takes the outputs to rest before the process ends.
  MasterLossHandler(const MasterLossConfig& config, const std::string& who, std::function<void()> stop_loop);

  /// One wall-timer tick (a ROS thread): `loop` may be null (not started yet).
  void poll(SampleLoop* loop);
  /// Stops the probing thread; poll() does nothing afterwards.
  void stop();

  bool lost() const { return watch_.lost(); }
  /// Why reset_fault cannot clear MASTER_LOST now ("" when the master lists this node).
  std::string resetRefusal() const;
  /// The "ROS master" entry of the driver's diagnostics.
  void addStatus(diagnostic_updater::DiagnosticStatusWrapper& status) const;

 private:
  void onLost(SampleLoop* loop);
  void onShutdown();

  MasterWatch watch_;
  std::unique_ptr<RosMasterChecker> checker_;
  std::string who_;
  std::function<void()> stop_loop_;
  bool shut_down_ = false;
};

}  // namespace xystage_driver
