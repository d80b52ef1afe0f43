// Back-pressure from the recorder in lockstep pacing. A lockstep loop runs as fast as it is allowed, and roscpp
// drops the oldest messages of a publisher whose queue is full: under heavy load the recorder fell behind by more
// than the samples publisher's queue and whole stretches of samples never reached the bag (1.4 M samples at load
// 30, none of them counted as lost by the driver). The loop therefore may not run more than `max_lead` samples
// past what the recorder reports written (`recorder/written_end`). The gate opens by itself when the recorder
// stops making progress for `stall_timeout` (a recorder that died must not hold the stage) or goes away.
// Real time is not paced by it: a real plant cannot wait, and the realtime pacer never reads it.
#pragma once

#include <atomic>
#include <cstdint>

namespace xystage_driver {

class RecordingGate {
 public:
  /// `max_lead` samples the loop may run ahead of the recorder; `stall_timeout_ns` (monotonic ns) without
  /// progress after which the gate opens.
  RecordingGate(std::uint64_t max_lead, std::int64_t stall_timeout_ns) noexcept
      : max_lead_(max_lead), stall_timeout_ns_(stall_timeout_ns) {}

  // ---- the recorder's side (ROS callback thread) ----
  /// The recorder has written every sample below `written_end`; `now_ns` monotonic.
  void recorded(std::uint64_t written_end, std::int64_t now_ns) noexcept {
    const std::uint64_t before = written_end_.load(std::memory_order_relaxed);
    if (written_end > before || !active_.load(std::memory_order_relaxed)) {
      written_end_.store(written_end > before ? written_end : before, std::memory_order_relaxed);
      last_progress_ns_.store(now_ns, std::memory_order_relaxed);
    }
    active_.store(true, std::memory_order_release);
  }
  /// No recorder any more (its publisher went away): the loop runs free until the next recorded().
  void recorderGone() noexcept { active_.store(false, std::memory_order_release); }

  // ---- the loop's side (any thread; lock-free) ----
  /// Whether the cycle with sample `index` may run at `now_ns`.
  bool mayRun(std::uint64_t index, std::int64_t now_ns) const noexcept {
    return withinLead(index) || now_ns - last_progress_ns_.load(std::memory_order_relaxed) > stall_timeout_ns_;
  }
  /// The clock-free part of mayRun(): no recorder, or `index` within the lead.
  bool withinLead(std::uint64_t index) const noexcept {
    return !active_.load(std::memory_order_acquire) || index < written_end_.load(std::memory_order_relaxed) + max_lead_;
  }
  std::uint64_t maxLead() const noexcept { return max_lead_; }

 private:
  const std::uint64_t max_lead_;
  const std::int64_t stall_timeout_ns_;
  std::atomic<std::uint64_t> written_end_{0};
  std::atomic<std::int64_t> last_progress_ns_{0};
  std::atomic<bool> active_{false};
};

}  // namespace xystage_driver
