// An actionlib server whose cancel subscription drops cancels stamped in the future.
//
// Why: actionlib::ActionServerBase::cancelCallback remembers the newest cancel stamp (last_cancel_) and RECALLs
// every goal stamped before it, so one "cancel all" stamped a day ahead blocks every goal for a day (issue 11
// item 6). actionlib::ActionServer keeps its cancel subscriber private, so the stamp cannot be checked before
// it reaches cancelCallback; this class is our own ActionServerBase (the four transport methods written here:
// the same topics, parameters and latching as ActionServer, so clients see no difference) whose cancel
// subscription looks at the stamp first. Dropping, not clamping: a cancel-all clamped to now + tolerance would
// still cancel every goal a client sends within the tolerance, and a client whose clock is that far off is
// broken; the warning names the stamp and the limit. Goals themselves are not touched.
#pragma once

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

  FilteredActionServer(const ros::NodeHandle& nh, const std::string& name, boost::function<void(GoalHandle)> goal_cb,
                       boost::function<void(GoalHandle)> cancel_cb, ros::Duration future_tolerance)
      : Base(goal_cb, cancel_cb, false), node_(nh, name), tolerance_(future_tolerance) {}

  ~FilteredActionServer() override = default;

  /// Cancels ignored so far because of their stamp.
  unsigned dropped() const { return dropped_; }

 protected:
  void initialize() override {
    int pub_queue = node_.param("actionlib_server_pub_queue_size", 50);
    int sub_queue = node_.param("actionlib_server_sub_queue_size", 50);
    if (pub_queue < 0) pub_queue = 50;
    if (sub_queue < 0) sub_queue = 50;
    result_pub_ = node_.advertise<ActionResult>("result", pub_queue);
    feedback_pub_ = node_.advertise<ActionFeedback>("feedback", pub_queue);
    status_pub_ = node_.advertise<actionlib_msgs::GoalStatusArray>("status", pub_queue, true);  // latched
    double frequency = 5.0;
    std::string key;
    if (node_.searchParam("actionlib_status_frequency", key)) node_.param(key, frequency, 5.0);
    this->status_list_timeout_ = ros::Duration(node_.param("status_list_timeout", 5.0));
    if (frequency > 0) {
      status_timer_ = node_.createTimer(ros::Duration(1.0 / frequency), [this](const ros::TimerEvent&) {
        boost::recursive_mutex::scoped_lock lock(this->lock_);
        if (this->started_) publishStatus();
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

  void publishStatus() override {
    boost::recursive_mutex::scoped_lock lock(this->lock_);
    actionlib_msgs::GoalStatusArray array;
    const ros::Time now = ros::Time::now();
    array.header.stamp = now;
    array.status_list.reserve(this->status_list_.size());
    for (auto it = this->status_list_.begin(); it != this->status_list_.end();) {
      array.status_list.push_back(it->status_);
      // A goal whose last handle went away is listed for status_list_timeout more, then forgotten.
      const bool expired =
          !it->handle_destruction_time_.isZero() && it->handle_destruction_time_ + this->status_list_timeout_ < now;
      it = expired ? this->status_list_.erase(it) : std::next(it);
    }
    status_pub_.publish(array);
  }

 private:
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
  unsigned dropped_ = 0;
  ros::Publisher result_pub_, feedback_pub_, status_pub_;
  ros::Subscriber goal_sub_, cancel_sub_;
  ros::Timer status_timer_;
};

}  // namespace xystage_control
