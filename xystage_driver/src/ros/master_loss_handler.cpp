#include "master_loss_handler.h"

#include <cstdio>
#include <utility>

#include <ros/console.h>
#include <ros/init.h>
#include <ros/wall_timer.h>

namespace xystage_driver {

MasterLossHandler::MasterLossHandler(const MasterLossConfig& config, const std::string& who,
                                     std::function<void()> stop_loop)
    : watch_(config),
      checker_(std::make_unique<RosMasterChecker>(config.check_period)),
      who_(who),
      stop_loop_(std::move(stop_loop)) {}

void MasterLossHandler::stop() {
  checker_.reset();
}

void MasterLossHandler::poll(SampleLoop* loop) {
  if (!checker_ || shut_down_) return;
  switch (watch_.poll(checker_->probe(), ros::WallTime::now().toSec())) {
    case MasterWatch::Event::kLost:
      onLost(loop);
      break;
    case MasterWatch::Event::kReturned: {
      const std::string node = RosMasterChecker::nodeName();
      ROS_WARN_NAMED(who_, "%s: the ROS master %s lists %s again; the loop holds (MASTER_LOST) until %s/reset_fault",
                     who_.c_str(), RosMasterChecker::masterUri().c_str(), node.c_str(), who_.c_str());
      break;
    }
    case MasterWatch::Event::kShutdown:
      onShutdown();
      break;
    case MasterWatch::Event::kNone:
      break;
  }
}

void MasterLossHandler::onLost(SampleLoop* loop) {
  std::string why = "the loop does not run";
  const bool held = loop && loop->running() && loop->latchFault(fault::kMasterLost, &why);
  const std::string what =
      held ? "output held (MASTER_LOST, safe state; the goal in flight is aborted)" : "the output could not be held: " + why;
  ROS_ERROR_NAMED(who_,
                  "%s: lost the ROS master %s: it %s; %s; the stack shuts down in %.1f s unless the master lists %s "
                  "again",
                  who_.c_str(), RosMasterChecker::masterUri().c_str(), describeMasterCheck(watch_.cause()), what.c_str(),
                  watch_.config().shutdown_after, RosMasterChecker::nodeName().c_str());
}

void MasterLossHandler::onShutdown() {
  shut_down_ = true;
  char message[512];
  std::snprintf(message, sizeof message,
                "%s: the ROS master %s %s for %.1f s (~master_loss/shutdown_after; first it %s). roscpp does "
                "not re-register with a restarted master, so no client could find or stop this stack: "
                "outputs to rest, shutting the stack down (exit status %d)",
                who_.c_str(), RosMasterChecker::masterUri().c_str(), describeMasterCheck(watch_.cause()),
                watch_.config().shutdown_after, describeMasterCheck(watch_.firstCause()), kExitStatus);
  ROS_FATAL_NAMED(who_, "%s", message);
  std::fprintf(stderr, "%s\n", message);
  if (stop_loop_) stop_loop_();  // the outputs first, whatever roscpp's shutdown then does with the master
  exitWithStatusOnShutdown(kExitStatus);
  ros::requestShutdown();  // the manager process ends; stage.launch marks it required
}

std::string MasterLossHandler::resetRefusal() const {
  if (!watch_.lost()) return "";
  return "fault still present: the ROS master " + RosMasterChecker::masterUri() + " " +
         describeMasterCheck(watch_.cause()) + " (MASTER_LOST)";
}

void MasterLossHandler::addStatus(diagnostic_updater::DiagnosticStatusWrapper& status) const {
  status.add("ROS master", RosMasterChecker::masterUri() +
                               (watch_.lost() ? std::string(" lost: it ") + describeMasterCheck(watch_.cause())
                                              : std::string(" lists ") + RosMasterChecker::nodeName()));
}

}  // namespace xystage_driver
