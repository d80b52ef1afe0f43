// The ROS side of MasterWatch: a thread that checks the master every check_period s of wall time
// (ros::master::check(), then lookupNode of this process's node name, compared with this process's XML-RPC
// URI) and keeps the latest outcome for the driver's wall timer to read (probe()). A thread of its own
// because a check blocks for as long as the master takes to answer (forever, if its host hangs: roscpp's
// XML-RPC calls to the master have no timeout); a hung check shows in the probe as a pending check.
// Not real-time; never touches the loop.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "xystage_driver/master_watch.h"

namespace xystage_driver {

class RosMasterChecker {
 public:
  /// Starts the thread; the first check runs at once.
  explicit RosMasterChecker(double check_period);
  /// Stops the thread; a check hung inside roscpp is left to end with the process (waits at most 1 s).
  ~RosMasterChecker();
  RosMasterChecker(const RosMasterChecker&) = delete;
  RosMasterChecker& operator=(const RosMasterChecker&) = delete;

  /// The latest outcome (wall times from ros::WallTime).
  MasterProbe probe() const;
  /// The master's URI and this node's name, for messages.
  static std::string masterUri();
  static std::string nodeName();

 private:
  struct Shared;  // outlives this object when a hung check keeps the thread inside roscpp
  static void run(std::shared_ptr<Shared> shared);
  static MasterCheck checkOnce();

  std::shared_ptr<Shared> shared_;
  std::thread thread_;
};

/// The nodelet manager's main() returns 0 after ros::spin(); after this call the process ends with `status`
/// once the nodelets are unloaded (at exit, or when this library is closed), or kExitWatchdog s later at the
/// latest (roscpp's own shutdown unregisters from the master, which may not answer).
void exitWithStatusOnShutdown(int status);

}  // namespace xystage_driver
