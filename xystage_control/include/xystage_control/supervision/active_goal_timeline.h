// Which trajectory goal each sample belongs to, for StageState.active_goal. Owned by the controller (the
// goal is its concept) and lent to the driver's publishing thread as a weak ActiveGoalSource through the
// LoopRegistry. The controller names a goal (non-real-time) from a sample index on; the publishing thread,
// which lags the loop by up to a ring's worth of samples, asks which goal was active when the sample it
// publishes ran. Tagging by sample index instead of "the goal active right now" keeps that lag from labelling
// samples of the previous move. One mutex, taken only by those two non-real-time threads: the sample loop
// never touches this class.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>

#include "xystage_driver/loop_host.h"

namespace xystage_control {

class ActiveGoalTimeline final : public xystage_driver::ActiveGoalSource {
 public:
  /// Entries kept: goal changes older than this many are forgotten (their samples were published long ago).
  static constexpr std::size_t kHistory = 32;

  /// From sample `from_index` on, the active goal is `goal_id` ("" = none). A change at an index at or
  /// before the latest one replaces the later entries (the newest call wins).
  void set(std::uint64_t from_index, const std::string& goal_id);

  /// The goal active when sample `index` ran ("" before the first set() and for forgotten entries).
  std::string at(std::uint64_t index) const;
  std::string activeGoal(std::uint64_t index) const override { return at(index); }

 private:
  struct Entry {
    std::uint64_t from_index;
    std::string goal_id;
  };
  mutable std::mutex mutex_;
  std::deque<Entry> entries_;  // ascending from_index
};

}  // namespace xystage_control
