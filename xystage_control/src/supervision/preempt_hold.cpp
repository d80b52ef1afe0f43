#include "xystage_control/supervision/preempt_hold.h"

#include <cstdio>
#include <utility>

namespace xystage_control {

void PreemptHold::arm(ControllerMode mode) {
  mode_.store(mode, std::memory_order_release);
  std::lock_guard<std::mutex> lock(mutex_);
  hold_.reset();
}

void PreemptHold::onPreempt() {
  xystage_driver::LoopStatistics s;
  const bool alive = link_->statistics(&s);  // before the offer: the hold cannot start before s.samples
  std::shared_ptr<const PreparedTrajectory> hold = law_->hold(mode_.load(std::memory_order_acquire));
  std::lock_guard<std::mutex> lock(mutex_);
  if (hold_) return;  // the first hold is the one that stopped the move
  hold_ = std::move(hold);
  next_index_ = alive ? static_cast<std::int64_t>(s.samples) : -1;
}

std::string PreemptHold::delay() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!hold_ || next_index_ < 0) return "";
  const std::int64_t held = hold_->start_index.load(std::memory_order_acquire);
  if (held < next_index_) return "";
  const std::int64_t n = held - next_index_;
  char text[200];
  std::snprintf(text, sizeof text,
                "; the loop held from sample %lld, %lld samples after the server received the request (within "
                "%.3f ms of loop time)",
                static_cast<long long>(held), static_cast<long long>(n), (n + 1) * sample_period_ * 1e3);
  return text;
}

}  // namespace xystage_control
