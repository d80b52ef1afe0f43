#include "xystage_control/supervision/active_goal_timeline.h"

namespace xystage_control {

void ActiveGoalTimeline::set(std::uint64_t from_index, const std::string& goal_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  while (!entries_.empty() && entries_.back().from_index >= from_index) entries_.pop_back();
  if (!entries_.empty() && entries_.back().goal_id == goal_id) return;  // no change
  entries_.push_back({from_index, goal_id});
  while (entries_.size() > kHistory) entries_.pop_front();
}

std::string ActiveGoalTimeline::at(std::uint64_t index) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = entries_.rbegin(); it != entries_.rend(); ++it) {
    if (it->from_index <= index) return it->goal_id;
  }
  return std::string();
}

}  // namespace xystage_control
