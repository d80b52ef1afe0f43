// The Trajectory action server of the controller nodelet: actionlib::SimpleActionServer's policy (one goal
// executes at a time on a thread of its own; a newer goal preempts the executing one and replaces a waiting
// one; cancel preempts), built on actionlib::ActionServer because SimpleActionServer does not tell its
// execute callback the id of the goal it runs, and the driver shows that id in StageState.active_goal.
// The transport is FilteredActionServer (actionlib's topics, but cancels stamped in the future are dropped).
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <actionlib/server/action_server_base.h>
#include <ros/node_handle.h>

#include "filtered_action_server.h"

namespace xystage_control {

template <class Action>
class SingleGoalServer {
 public:
  using Server = FilteredActionServer<Action>;
  using GoalHandle = typename Server::GoalHandle;
  using Result = typename Server::Result;
  /// Runs one goal on the server's thread. The handle is accepted (ACTIVE) when it is called; the
  /// callback must end it (setSucceeded / setAborted / setCanceled) and should poll preemptRequested().
  using Execute = std::function<void(GoalHandle&)>;
  /// Called the moment the executing goal is cancelled or a newer goal arrives (on the ROS callback thread,
  /// with the server's locks held): it must only hand the law a hold, so that the loop stops the old move at
  /// its next sample instead of when the execute callback next looks at preemptRequested().
  using Preempt = std::function<void()>;

  /// `cancel_future_tolerance`: cancels stamped later than now + this are ignored (FilteredActionServer).
  SingleGoalServer(const ros::NodeHandle& nh, const std::string& name, Execute execute, Preempt preempt = Preempt(),
                   ros::Duration cancel_future_tolerance = ros::Duration(1.0))
      : execute_(std::move(execute)),
        preempt_hook_(std::move(preempt)),
        server_(
            nh, name, [this](GoalHandle g) { onGoal(g); }, [this](GoalHandle g) { onCancel(g); },
            cancel_future_tolerance, &SingleGoalServer::completeResult),
        worker_([this] { run(); }) {}

  ~SingleGoalServer() { shutdown(); }

  SingleGoalServer(const SingleGoalServer&) = delete;
  SingleGoalServer& operator=(const SingleGoalServer&) = delete;

  /// Start taking goals (subscribe and advertise).
  void start() { server_.start(); }

  /// True when the executing goal was cancelled, a newer goal is waiting, or the server shuts down.
  bool preemptRequested() const { return preempt_.load(std::memory_order_acquire); }

  /// Preempt the executing goal, cancel a waiting one and join the thread. Idempotent.
  void shutdown() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
      stopping_ = true;
      preempt_.store(true, std::memory_order_release);
    }
    wake_.notify_all();
    if (worker_.joinable()) worker_.join();
    GoalHandle left;
    bool was_waiting = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      std::swap(was_waiting, waiting_);
      std::swap(left, waiting_goal_);
    }
    // Outside mutex_: the handle takes the ActionServer's lock, which onGoal() holds while taking mutex_.
    if (was_waiting) {
      left.setCanceled(cancelled("recalled: the controller shut down before this goal started"), "shut down");
    }
  }

 private:
  static constexpr const char* kReplaced = "recalled: replaced by a newer goal before it started";
  static constexpr const char* kCancelledEarly = "recalled: cancelled before it started";
  static constexpr const char* kCancelledBeforeArrival = "recalled: cancelled before the server received the goal";

  // A RECALLED result says why in the result too (not only in the status text). Needs the Trajectory result's
  // error_code / error_string and PREEMPTED constant.
  static Result cancelled(const std::string& why) {
    Result r;
    r.error_code = Result::PREEMPTED;
    r.error_string = why;
    return r;
  }

  // Every result goes through here (FilteredActionServer's hook). The RECALLED results ActionServerBase makes
  // itself (a goal cancelled by id before it arrived, or stamped before the last cancel) carry an empty Result,
  // error_code SUCCESS: give them the code and reason of our own recalls.
  static void completeResult(const actionlib_msgs::GoalStatus& status, Result& r) {
    using actionlib_msgs::GoalStatus;
    if ((status.status != GoalStatus::RECALLED && status.status != GoalStatus::PREEMPTED) || !r.error_string.empty()) {
      return;
    }
    r.error_code = Result::PREEMPTED;
    const char* what = status.status == GoalStatus::RECALLED ? "recalled: " : "preempted: ";
    r.error_string = status.text.empty() ? std::string(kCancelledBeforeArrival) : what + status.text;
  }

  // ActionServer callbacks: called with the ActionServer's lock held (so the handle methods called here
  // re-enter that lock; the worker never calls them while holding mutex_).
  void onGoal(GoalHandle goal) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) {
      goal.setRejected(Result(), "the controller is shutting down");
      return;
    }
    if (waiting_) waiting_goal_.setCanceled(cancelled(kReplaced), kReplaced);
    waiting_goal_ = goal;
    waiting_ = true;
    if (executing_) requestPreempt();
    wake_.notify_one();
  }

  void onCancel(GoalHandle goal) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (waiting_ && waiting_goal_ == goal) {
      waiting_goal_.setCanceled(cancelled(kCancelledEarly), kCancelledEarly);
      waiting_ = false;
      waiting_goal_ = GoalHandle();
    } else if (executing_ && executing_goal_ == goal) {
      requestPreempt();
    }
  }

  // With mutex_ held. The flag first: an execute callback that plays its move after the hook ran sees it.
  void requestPreempt() {
    preempt_.store(true, std::memory_order_release);
    if (preempt_hook_) preempt_hook_();
  }

  void run() {
    for (;;) {
      GoalHandle goal;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stopping_ || waiting_; });
        if (stopping_) return;
        std::swap(goal, waiting_goal_);  // no copy left behind: an ended goal's handle goes with its execution
        waiting_ = false;
        executing_goal_ = goal;
        executing_ = true;
        preempt_.store(false, std::memory_order_release);
      }
      goal.setAccepted();  // a cancel arriving meanwhile is seen through preemptRequested()
      execute_(goal);
      std::lock_guard<std::mutex> lock(mutex_);
      executing_ = false;
      executing_goal_ = GoalHandle();
      // A newer goal that arrived during execution runs next with a fresh preempt flag.
    }
  }

  Execute execute_;
  Preempt preempt_hook_;
  Server server_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  bool waiting_ = false;
  bool executing_ = false;
  GoalHandle waiting_goal_;
  GoalHandle executing_goal_;
  std::atomic<bool> preempt_{false};
  std::thread worker_;  // last: starts after everything it uses is constructed
};

}  // namespace xystage_control
