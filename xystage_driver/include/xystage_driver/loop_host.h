// What a controller living in the driver's process sees of the sample loop, and the process-wide
// registry through which a controller nodelet finds the loop of the driver nodelet it belongs to.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "xystage_driver/control_law.h"

namespace xystage_driver {

/// Loop statistics readable from any thread (the implementation keeps them in atomics).
struct LoopStatistics {
  std::uint64_t samples = 0;           ///< samples run since start
  std::uint64_t missed_deadlines = 0;  ///< real-time pacing only
  std::uint64_t lost_samples = 0;      ///< samples that could not be handed off (real-time pacing only)
  std::uint32_t fault_flags = 0;       ///< current fault:: bits (kSafeState while held safe)
  double sample_period = 0.0;          ///< s, nominal
  double time = 0.0;                   ///< s, loop time of the latest sample
};

class LoopHost {
 public:
  virtual ~LoopHost() = default;

  // ---- not real-time safe: call from ROS/spinner threads ----

  /// Hand `law` to the loop. Blocks until the loop thread has called law->starting(). The caller keeps
  /// ownership and must keep `law` alive until detachController() returns. Returns false (with a
  /// reason) when another law is attached or the loop is not running.
  virtual bool attachController(ControlLaw* law, std::string* why_not) = 0;

  /// Take `law` out of the loop. Blocks until the loop thread no longer calls it; afterwards the loop
  /// holds the last command (or follows open-loop voltage commands).
  virtual void detachController(ControlLaw* law) = 0;

  /// Register an observer of the full-rate sample stream (called on the drain thread). The observer
  /// must outlive its registration; remove it before destroying it.
  virtual void addSampleObserver(SampleObserver* observer) = 0;
  virtual void removeSampleObserver(SampleObserver* observer) = 0;

  virtual double samplePeriod() const = 0;
  virtual LoopStatistics statistics() const = 0;

  /// Name the trajectory goal the attached controller executes from now on ("" = none; shown in
  /// StageState.active_goal). Applies from the next sample the loop runs (statistics().samples): call it
  /// before handing the move to the law, and clear it once the move has ended, aborted or been preempted.
  /// Kept under a mutex the loop thread never takes.
  virtual void setActiveGoal(const std::string& goal_id) = 0;
  /// The goal that was active when sample `index` ran ("" when none); for the publishing thread.
  virtual std::string activeGoal(std::uint64_t index) const = 0;
};

/// Process-wide map from a loop's name (the driver nodelet's resolved namespace, e.g. "/xystage/driver")
/// to its LoopHost. Lives in the xystage_driver core library, so nodelets loaded into the same manager
/// share it.
class LoopRegistry {
 public:
  static LoopRegistry& instance();

  void add(const std::string& name, LoopHost* host);
  void remove(const std::string& name, LoopHost* host);
  /// nullptr when no loop of that name is registered.
  LoopHost* find(const std::string& name) const;

 private:
  mutable std::mutex mutex_;
  std::unordered_map<std::string, LoopHost*> hosts_;
};

}  // namespace xystage_driver
