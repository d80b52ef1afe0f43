// An actionlib server that keeps its promises under a goal flood and drops cancels stamped in the future.
//
// Why our own ActionServerBase (the four transport methods written here: the same topics, parameters and latching
// as actionlib::ActionServer, so clients see no difference), and what it changes:
// - Cancels stamped in the future are dropped: ActionServerBase::cancelCallback remembers the
//   newest cancel stamp and RECALLs every goal stamped before it, so one "cancel all" stamped a day ahead blocks
//   every goal for a day. ActionServer keeps its cancel subscriber private; here the subscription looks at the stamp
//   first. Dropping, not clamping: a cancel-all clamped to now + tolerance would still cancel every goal a client
//   sends within the tolerance; the warning names the stamp and the limit.
// - A flood loses no result. ActionServer publishes the whole status list (every goal of the last
//   status_list_timeout) with every result and cancel, O(goals^2) bytes in a flood, into queues of 50 shared with
//   nothing else; a client busy decoding them let its 50-deep result queue on the server overflow (roscpp drops
//   the oldest silently). Here a status change is published at once when the last status went out more than
//   `status_min_interval` ago, else once at the end of that interval (results carry their own status, so
//   clients lose nothing); results have their own deep queue (`result_queue_size`); goals and cancels wait in
//   deep subscriber queues instead of being dropped while the spinner is busy.
// - Retention is bounded: ActionServerBase never forgets a goal whose forget time is zero (a
//   goal or a cancel by id with a zero stamp that ended without a handle); here every ended goal is forgotten
//   status_list_timeout after its last handle went away, and at most `status_list_max_ended` ended goals are kept
//   (the oldest forgotten first). Once a flood of ended goals (kTrimAfter or more listed at once) has all been
//   forgotten, the freed heap is handed back to the system (malloc_trim).
// - A RECALLED or PREEMPTED result that ActionServerBase makes itself (a goal cancelled by id before it arrived,
//   or stamped before the last cancel) gets a reason through the `complete_result` hook.
#pragma once

#include <malloc.h>

#include <algorithm>
#include <functional>
#include <string>

#include <actionlib/enclosure_deleter.h>
#include <actionlib/server/action_server_base.h>
#include <actionlib_msgs/GoalID.h>
#include <actionlib_msgs/GoalStatusArray.h>
#include <ros/ros.h>

namespace xystage_control {

/// Pure rule (unit-tested): whether a cancel stamped `stamp` is accepted at time `now`. A zero stamp means
/// "now" in actionlib (cancel by id, or everything), and is always accepted.
inline bool cancelStampAcceptable(const ros::Time& stamp, const ros::Time& now, const ros::Duration& tolerance) {
  return stamp.isZero() || stamp <= now + tolerance;
}

template <class ActionSpec>
class FilteredActionServer : public actionlib::ActionServerBase<ActionSpec> {
 public:
  using Base = actionlib::ActionServerBase<ActionSpec>;
  using GoalHandle = typename Base::GoalHandle;
  ACTION_DEFINITION(ActionSpec)
  /// Called on every result before it goes out (with the server's lock held): may fill in what is missing.
  using CompleteResult = std::function<void(const actionlib_msgs::GoalStatus&, Result&)>;

  FilteredActionServer(const ros::NodeHandle& nh, const std::string& name, boost::function<void(GoalHandle)> goal_cb,
                       boost::function<void(GoalHandle)> cancel_cb, ros::Duration future_tolerance,
                       CompleteResult complete_result = CompleteResult())
      : Base(goal_cb, cancel_cb, false),
        node_(nh, name),
        tolerance_(future_tolerance),
        complete_result_(std::move(complete_result)) {}

  ~FilteredActionServer() override = default;

  /// Cancels ignored so far because of their stamp.
  unsigned dropped() const { return dropped_; }

 protected:
  void initialize() override {
    const int pub_queue = queueSize("actionlib_server_pub_queue_size", 50);  // feedback
    const int sub_queue = queueSize("actionlib_server_sub_queue_size", 1000);
    const int result_queue = queueSize("result_queue_size", 1000);
    result_pub_ = node_.advertise<ActionResult>("result", result_queue);
    feedback_pub_ = node_.advertise<ActionFeedback>("feedback", pub_queue);
    // latched; each status supersedes the one before, so a short queue loses nothing a client needs
    status_pub_ = node_.advertise<actionlib_msgs::GoalStatusArray>("status", 10, true);
    double frequency = 5.0;
    std::string key;
    if (node_.searchParam("actionlib_status_frequency", key)) node_.param(key, frequency, 5.0);
    this->status_list_timeout_ = ros::Duration(node_.param("status_list_timeout", 5.0));
    max_ended_ = static_cast<std::size_t>(std::max(1, node_.param("status_list_max_ended", 1000)));
    min_interval_ = ros::WallDuration(std::max(0.0, node_.param("status_min_interval", 0.02)));
    if (frequency > 0) {
      // On the wall clock: a lockstep loop that pauses while idle stops ROS time, and a client's wait_for_server
      // needs a status message.
      status_timer_ = node_.createWallTimer(ros::WallDuration(1.0 / frequency), [this](const ros::WallTimerEvent&) {
        boost::recursive_mutex::scoped_lock lock(this->lock_);
        if (this->started_) sendStatus();
      });
    }
    if (!min_interval_.isZero()) {
      pending_timer_ = node_.createWallTimer(min_interval_, [this](const ros::WallTimerEvent&) {
        boost::recursive_mutex::scoped_lock lock(this->lock_);
        if (this->started_ && status_pending_) sendStatus();
      });
    }
    goal_sub_ = node_.subscribe<ActionGoal>(
        "goal", sub_queue, [this](const boost::shared_ptr<const ActionGoal>& g) { this->goalCallback(g); });
    cancel_sub_ = node_.subscribe<actionlib_msgs::GoalID>(
        "cancel", sub_queue, [this](const actionlib_msgs::GoalIDConstPtr& id) { onCancel(id); });
  }

  void publishResult(const actionlib_msgs::GoalStatus& status, const Result& result) override {
    boost::recursive_mutex::scoped_lock lock(this->lock_);
    boost::shared_ptr<ActionResult> msg(new ActionResult);
    msg->header.stamp = ros::Time::now();
    msg->status = status;
    msg->result = result;
    if (complete_result_) complete_result_(status, msg->result);
    result_pub_.publish(msg);
    publishStatus();
  }

  void publishFeedback(const actionlib_msgs::GoalStatus& status, const Feedback& feedback) override {
    boost::recursive_mutex::scoped_lock lock(this->lock_);
    boost::shared_ptr<ActionFeedback> msg(new ActionFeedback);
    msg->header.stamp = ros::Time::now();
    msg->status = status;
    msg->feedback = feedback;
    feedback_pub_.publish(msg);
  }

  // ActionServerBase calls this on every change: at once when the last status is old enough, else at the end of
  // status_min_interval (pending_timer_).
  void publishStatus() override {
    boost::recursive_mutex::scoped_lock lock(this->lock_);
    if (min_interval_.isZero() || ros::WallTime::now() - last_sent_ >= min_interval_) {
      sendStatus();
    } else {
      status_pending_ = true;
    }
  }

 private:
  int queueSize(const std::string& key, int fallback) {
    const int size = node_.param(key, fallback);
    return size > 0 ? size : fallback;
  }

  // With lock_ held: forget what is due, publish the rest.
  void sendStatus() {
    forgetEnded();
    actionlib_msgs::GoalStatusArray array;
    array.header.stamp = ros::Time::now();
    array.status_list.reserve(this->status_list_.size());
    for (const auto& tracker : this->status_list_) array.status_list.push_back(tracker.status_);
    status_pub_.publish(array);
    last_sent_ = ros::WallTime::now();
    status_pending_ = false;
  }

  // A goal with no handle left ("ended": its tracker expired) is listed for status_list_timeout after its last
  // handle went away, then forgotten; beyond max_ended_ such goals the oldest go first. A zero forget time (set by
  // ActionServerBase from a zero goal or cancel stamp, which it would keep forever) starts the clock now, and such an
  // entry is only erased at a later pass: a handle's deleter that is just waiting for lock_ still finds its entry.
  void forgetEnded() {
    const ros::Time now = ros::Time::now();
    std::size_t ended = 0;
    for (auto& tracker : this->status_list_) {
      if (!tracker.handle_tracker_.expired()) continue;
      ++ended;
      if (tracker.handle_destruction_time_.isZero()) tracker.handle_destruction_time_ = now;
    }
    for (auto it = this->status_list_.begin(); it != this->status_list_.end();) {
      const bool erasable = it->handle_tracker_.expired() && it->handle_destruction_time_ < now;
      const bool due = erasable && (ended > max_ended_ || it->handle_destruction_time_ + this->status_list_timeout_ < now);
      if (due) --ended;
      it = due ? this->status_list_.erase(it) : std::next(it);
    }
    // After a flood has ended and been forgotten, hand the freed heap back (glibc keeps it otherwise: the manager's
    // RSS stayed ~2 MiB up for good). Off the loop's thread; the loop allocates nothing, so it never waits on this.
    peak_ended_ = std::max(peak_ended_, ended);
    if (this->status_list_.empty() && peak_ended_ >= kTrimAfter) {
      malloc_trim(0);
      peak_ended_ = 0;
    }
  }

  void onCancel(const actionlib_msgs::GoalIDConstPtr& id) {
    const ros::Time now = ros::Time::now();
    if (!cancelStampAcceptable(id->stamp, now, tolerance_)) {
      ++dropped_;
      ROS_WARN(
          "%s: ignored a cancel (goal id '%s') stamped %.3f s, more than %.3f s after now (%.3f s): "
          "actionlib would recall every goal stamped before it",
          node_.getNamespace().c_str(), id->id.c_str(), id->stamp.toSec(), tolerance_.toSec(), now.toSec());
      return;
    }
    this->cancelCallback(id);
  }

  ros::NodeHandle node_;
  ros::Duration tolerance_;
  CompleteResult complete_result_;
  unsigned dropped_ = 0;
  static constexpr std::size_t kTrimAfter = 200;  // ended goals listed at once that count as a flood
  std::size_t max_ended_ = 1000;
  std::size_t peak_ended_ = 0;
  ros::WallDuration min_interval_;
  ros::WallTime last_sent_;
  bool status_pending_ = false;  // with lock_ held
  ros::Publisher result_pub_, feedback_pub_, status_pub_;
  ros::Subscriber goal_sub_, cancel_sub_;
  ros::WallTimer status_timer_;
  ros::WallTimer pending_timer_;
};

}  // namespace xystage_control
