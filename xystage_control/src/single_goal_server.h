// The Trajectory action server of the controller nodelet: actionlib::SimpleActionServer's policy (one goal
// executes at a time on a thread of its own; a newer goal preempts the executing one and replaces a waiting
// one; cancel preempts), built on actionlib::ActionServer because SimpleActionServer does not tell its
// execute callback the id of the goal it runs, and the driver shows that id in StageState.active_goal.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <actionlib/server/action_server.h>
#include <ros/node_handle.h>

namespace xystage_control {

template <class Action>
class SingleGoalServer {
 public:
  using Server = actionlib::ActionServer<Action>;
  using GoalHandle = typename Server::GoalHandle;
  using Result = typename Server::Result;
  /// Runs one goal on the server's thread. The handle is accepted (ACTIVE) when it is called; the
  /// callback must end it (setSucceeded / setAborted / setCanceled) and should poll preemptRequested().
  using Execute = std::function<void(GoalHandle&)>;

  SingleGoalServer(const ros::NodeHandle& nh, const std::string& name, Execute execute)
      : execute_(std::move(execute)),
        server_(nh, name, [this](GoalHandle g) { onGoal(g); }, [this](GoalHandle g) { onCancel(g); }, false),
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
    if (was_waiting) left.setCanceled(Result(), "the controller shut down before this goal started");
  }

 private:
  // ActionServer callbacks: called with the ActionServer's lock held (so the handle methods called here
  // re-enter that lock; the worker never calls them while holding mutex_).
  void onGoal(GoalHandle goal) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) {
      goal.setRejected(Result(), "the controller is shutting down");
      return;
    }
    if (waiting_) waiting_goal_.setCanceled(Result(), "replaced by a newer goal before it started");
    waiting_goal_ = goal;
    waiting_ = true;
    if (executing_) preempt_.store(true, std::memory_order_release);
    wake_.notify_one();
  }

  void onCancel(GoalHandle goal) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (waiting_ && waiting_goal_ == goal) {
      waiting_goal_.setCanceled(Result(), "cancelled before it started");
      waiting_ = false;
    } else if (executing_ && executing_goal_ == goal) {
      preempt_.store(true, std::memory_order_release);
    }
  }

  void run() {
    for (;;) {
      GoalHandle goal;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stopping_ || waiting_; });
        if (stopping_) return;
        goal = waiting_goal_;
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
