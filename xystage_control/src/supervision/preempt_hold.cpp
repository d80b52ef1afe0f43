#include "xystage_control/supervision/preempt_hold.h"

#include <cstdio>
#include <utility>

namespace xystage_control {

void PreemptHold::arm(ControllerMode mode) {
  mode_.store(mode, std::memory_order_release);
  std::lock_guard<std::mutex> lock(mutex_);
  hold_.reset();
  next_index_ = -1;
  offered_index_ = -1;
  before_play_ = false;
}

void PreemptHold::onPreempt() {
  offerHold(false);
}

void PreemptHold::holdBeforePlay() {
  offerHold(true);
}

void PreemptHold::offerHold(bool before_play) {
  std::lock_guard<std::mutex> lock(mutex_);
  // The first hold is the one that stops the move; a second offer would replace it before the loop took it (its
  // start index, the figure, would then never be set).
  if (hold_) return;
  xystage_driver::LoopStatistics s;
  const bool alive = link_->statistics(&s);  // before the offer: the hold cannot start before s.samples
  hold_ = law_->hold(mode_.load(std::memory_order_acquire));
  next_index_ = alive ? static_cast<std::int64_t>(s.samples) : -1;
  xystage_driver::LoopStatistics after;
  offered_index_ = alive && link_->statistics(&after) ? static_cast<std::int64_t>(after.samples) : -1;
  before_play_ = before_play;
}

std::string PreemptHold::delay() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!hold_) return "; no receipt-to-hold figure: no hold was offered for this move";
  if (next_index_ < 0) {
    return "; no receipt-to-hold figure: the sample loop's statistics were unavailable when the request arrived "
           "(loop gone?)";
  }
  const std::int64_t held = hold_->start_index.load(std::memory_order_acquire);
  if (held < 0) return "; no receipt-to-hold figure: the loop had not taken the hold when the result was made";
  if (held < next_index_) return "; no receipt-to-hold figure: the loop's sample count ran ahead of the hold";
  const std::int64_t n = held - next_index_;
  const char* after = before_play_ ? "the move was handed to the loop (the request arrived while it was being prepared)"
                                   : "the server received the request";
  char text[340];
  int used = std::snprintf(text, sizeof text,
                           "; the loop held from sample %lld, %lld samples after %s (within %.3f ms of loop time",
                           static_cast<long long>(held), static_cast<long long>(n), after, (n + 1) * sample_period_ * 1e3);
  if (offered_index_ > next_index_ && used > 0 && used < static_cast<int>(sizeof text)) {
    // The hook's own thread was not run for a while between the receipt and the offer (no real-time priority):
    // say so, so that the figure is not read as the loop's delay.
    used += std::snprintf(text + used, sizeof text - used, "; the hold was offered at sample %lld",
                          static_cast<long long>(offered_index_));
  }
  if (used > 0 && used < static_cast<int>(sizeof text)) std::snprintf(text + used, sizeof text - used, ")");
  return text;
}

}  // namespace xystage_control
