// The controller's handle on the driver's sample loop: a std::weak_ptr<LoopHost> found in the LoopRegistry
// and locked for each use, so that a driver unloaded first shows up as "the loop is gone" (false from the
// calls below) instead of a dangling pointer. It also owns the controller's ActiveGoalTimeline and lends it
// to the driver's state publisher (StageState.active_goal). ROS-free; not real-time safe (ROS threads only).
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "xystage_control/supervision/active_goal_timeline.h"
#include "xystage_driver/control_law.h"
#include "xystage_driver/loop_host.h"

namespace xystage_control {

class LoopLink {
 public:
  /// `loop_name`: the driver's registry name (e.g. "/xystage/driver").
  explicit LoopLink(std::string loop_name,
                    xystage_driver::LoopRegistry& registry = xystage_driver::LoopRegistry::instance());
  ~LoopLink() { detach(); }
  LoopLink(const LoopLink&) = delete;
  LoopLink& operator=(const LoopLink&) = delete;

  enum class Attach { kAttached, kNoLoop, kWrongPeriod, kRefused };

  /// Find the loop, check its sample period against `expected_period` (s, within 1e-12 s), register
  /// `observer` and attach `law` (both must outlive the attachment), and lend the loop the active-goal
  /// timeline. `why` says what failed. Call once per link; a second attach after success returns kRefused.
  Attach attach(xystage_driver::ControlLaw* law, xystage_driver::SampleObserver* observer, double expected_period,
                std::string* why);
  /// Undo attach() if the loop still exists; a no-op when it is gone or was never attached.
  void detach();

  bool attached() const { return attached_.load(std::memory_order_acquire); }
  /// True while attached and the driver still owns its loop.
  bool alive() const;
  /// The loop's statistics; false (and `out` untouched) when not attached or the loop is gone.
  bool statistics(xystage_driver::LoopStatistics* out) const;
  /// Name `goal_id` ("" = none) as the active goal from the next sample the loop runs
  /// (statistics().samples). False when the loop is gone.
  bool setActiveGoal(const std::string& goal_id);
  const ActiveGoalTimeline& goals() const { return *goals_; }
  const std::string& name() const { return name_; }

 private:
  std::shared_ptr<xystage_driver::LoopHost> lock() const;

  const std::string name_;
  xystage_driver::LoopRegistry& registry_;
  const std::shared_ptr<ActiveGoalTimeline> goals_ = std::make_shared<ActiveGoalTimeline>();
  mutable std::mutex mutex_;  // host_, law_, observer_: the attach timer, the action thread and shutdown
  std::weak_ptr<xystage_driver::LoopHost> host_;
  xystage_driver::ControlLaw* law_ = nullptr;
  xystage_driver::SampleObserver* observer_ = nullptr;
  std::atomic<bool> attached_{false};
};

}  // namespace xystage_control
