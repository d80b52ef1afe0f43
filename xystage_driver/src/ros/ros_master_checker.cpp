#include "xystage_driver/ros/ros_master_checker.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include <ros/master.h>
#include <ros/ros.h>
#include <ros/xmlrpc_manager.h>

namespace xystage_driver {

namespace {
constexpr double kExitWatchdog = 10.0;  // s
std::atomic<int> g_exit_status{0};

void exitWithStatus() {
  std::fflush(nullptr);
  std::_Exit(g_exit_status.load());
}
}  // namespace

void exitWithStatusOnShutdown(int status) {
  g_exit_status.store(status);
  std::atexit(exitWithStatus);
  std::thread([] {
    std::this_thread::sleep_for(std::chrono::duration<double>(kExitWatchdog));
    std::fprintf(stderr, "xystage driver: the process did not end within %.0f s of the shutdown request: exiting\n",
                 kExitWatchdog);
    exitWithStatus();
  }).detach();
}

struct RosMasterChecker::Shared {
  double period = 0.2;
  mutable std::mutex mutex;
  std::condition_variable wake;
  bool stop = false;
  bool finished = false;
  MasterProbe probe;
};

RosMasterChecker::RosMasterChecker(double check_period) : shared_(std::make_shared<Shared>()) {
  shared_->period = check_period;
  thread_ = std::thread(&RosMasterChecker::run, shared_);
}

RosMasterChecker::~RosMasterChecker() {
  std::unique_lock<std::mutex> lock(shared_->mutex);
  shared_->stop = true;
  shared_->wake.notify_all();
  if (shared_->wake.wait_for(lock, std::chrono::seconds(1), [this] { return shared_->finished; })) {
    lock.unlock();
    thread_.join();
  } else {
    lock.unlock();
    thread_.detach();  // inside a master call that does not return; it holds its own Shared
  }
}

MasterProbe RosMasterChecker::probe() const {
  std::lock_guard<std::mutex> lock(shared_->mutex);
  return shared_->probe;
}

std::string RosMasterChecker::masterUri() {
  return ros::master::getURI();
}

std::string RosMasterChecker::nodeName() {
  return ros::this_node::getName();
}

void RosMasterChecker::run(std::shared_ptr<Shared> shared) {
  std::unique_lock<std::mutex> lock(shared->mutex);
  while (!shared->stop) {
    shared->probe.pending_since = ros::WallTime::now().toSec();
    lock.unlock();
    const MasterCheck result = checkOnce();
    lock.lock();
    shared->probe.last = result;
    shared->probe.pending_since = -1.0;
    shared->wake.wait_for(lock, std::chrono::duration<double>(shared->period), [&] { return shared->stop; });
  }
  shared->finished = true;
  shared->wake.notify_all();
}

MasterCheck RosMasterChecker::checkOnce() {
  if (!ros::master::check()) return MasterCheck::kUnreachable;
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = ros::this_node::getName();
  if (!ros::master::execute("lookupNode", args, result, payload, false)) {
    // [code, message, value]: code -1 is the master's "unknown node"; anything else is a failed call.
    const bool answered = result.getType() == XmlRpc::XmlRpcValue::TypeArray && result.size() == 3 &&
                          result[0].getType() == XmlRpc::XmlRpcValue::TypeInt;
    return answered ? MasterCheck::kUnregistered : MasterCheck::kUnreachable;
  }
  if (payload.getType() != XmlRpc::XmlRpcValue::TypeString) return MasterCheck::kUnregistered;
  // Another process registered under our name (the master then tells us to shut down anyway).
  if (static_cast<std::string>(payload) != ros::XMLRPCManager::instance()->getServerURI()) {
    return MasterCheck::kUnregistered;
  }
  return MasterCheck::kRegistered;
}

}  // namespace xystage_driver
