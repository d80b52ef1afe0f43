// What a controller living in the driver's process sees of the sample loop, and the process-wide
// registry through which a controller nodelet finds the loop of the driver nodelet it belongs to.
//
// Ownership: the driver nodelet owns its loop (std::shared_ptr<LoopHost>); the registry and the controller
// hold std::weak_ptr only, and lock it for each use. When the driver unloads first, the controller's next
// lock() fails and it reports that the loop is gone instead of calling through a dangling pointer. The
// controller in turn owns what it knows about goals (ActiveGoalSource) and lends the driver a weak_ptr to it.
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
  std::uint64_t samples = 0;           ///< one past the latest index: samples run + skipped_samples
  std::uint64_t missed_deadlines = 0;  ///< real-time pacing only: late samples + skipped slots
  std::uint64_t skipped_samples = 0;   ///< indices skipped to stay on the wall-clock grid (real-time, skip policy)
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
};

/// Which trajectory goal a sample belongs to (StageState.active_goal). A controller concept: the controller
/// implements and owns it; the driver's publishing thread only asks. Not real-time safe.
class ActiveGoalSource {
 public:
  virtual ~ActiveGoalSource() = default;
  /// The goal that was active when sample `index` ran ("" when none).
  virtual std::string activeGoal(std::uint64_t index) const = 0;
};

/// Process-wide directory from a loop's name (the driver nodelet's resolved namespace, e.g. "/xystage/driver")
/// to its LoopHost, and to the active-goal source the attached controller lends it. Owns nothing: weak
/// pointers only, so an entry whose owner is gone reads as absent. Lives in the xystage_driver core library,
/// so nodelets loaded into the same manager share it.
class LoopRegistry {
 public:
  static LoopRegistry& instance();

  /// Register `host` under `name` (replacing an earlier entry). The caller keeps the owning pointer.
  void add(const std::string& name, const std::shared_ptr<LoopHost>& host);
  /// Remove `name` if it still names `host` (or an owner that is gone).
  void remove(const std::string& name, const LoopHost* host);
  /// Expired (lock() gives nullptr) when no loop of that name is registered or its owner is gone.
  std::weak_ptr<LoopHost> find(const std::string& name) const;

  /// The controller attached to loop `name` lends that loop's publisher its view of the active goal; the
  /// registry does not keep it alive. False when no loop of that name is registered.
  bool lendActiveGoalSource(const std::string& name, const std::weak_ptr<const ActiveGoalSource>& source);
  /// The goal active when sample `index` of loop `name` ran; "" when no source is lent or it is gone.
  std::string activeGoal(const std::string& name, std::uint64_t index) const;

 private:
  struct Entry {
    std::weak_ptr<LoopHost> host;
    std::weak_ptr<const ActiveGoalSource> goals;
  };
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Entry> entries_;
};

}  // namespace xystage_driver
