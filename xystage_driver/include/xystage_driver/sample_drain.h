// The hand-off of every Sample from the loop thread to the observers: a bounded lock-free SPSC ring that
// the loop pushes into and a drain (its own thread, or the caller of drainOnce()) that delivers the
// samples to the observers in contiguous runs of indices, each run carrying the number of samples lost
// just before it (`lost_before`; only real-time pacing drops samples, when the ring is full). A run also
// ends where the loop skipped indices (Sample::skipped_before > 0); a dropped sample's skipped_before is
// carried to the next sample handed over, so a skip is never hidden by a loss.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "xystage_driver/control_law.h"
#include "xystage_driver/handoff/spsc_ring.h"

namespace xystage_driver {

class SampleDrain {
 public:
  /// `ring_capacity` samples buffered (rounded up to 2^k), at most `block` samples per observer call.
  SampleDrain(std::size_t ring_capacity, std::size_t block);
  ~SampleDrain();

  SampleDrain(const SampleDrain&) = delete;
  SampleDrain& operator=(const SampleDrain&) = delete;

  // ---- real-time safe: the loop thread only (producer) ----

  /// Hand `sample` over; false (nothing taken) when the ring is full.
  bool push(const Sample& sample) noexcept;
  /// `sample` did not fit and is dropped: counted, and reported with the next one that does (which also
  /// takes over its skipped_before).
  void drop(const Sample& sample) noexcept;

  // ---- not real-time safe ----

  void addObserver(SampleObserver* observer);
  void removeObserver(SampleObserver* observer);
  /// Start the drain thread (it polls the ring every 0.5 ms while empty).
  void startThread();
  /// The producer has finished: deliver what is left, then join the drain thread. Idempotent.
  void finishThread();
  /// Deliver what is in the ring now on the calling thread (the consumer: no drain thread may run).
  /// Returns the number of samples taken out of the ring.
  std::size_t drainOnce();
  /// Samples dropped so far (any thread).
  std::uint64_t lost() const noexcept { return lost_.load(std::memory_order_relaxed); }

 private:
  struct Entry {
    Sample sample;
    std::uint64_t lost_before = 0;
  };
  void drainThread();

  SpscRing<Entry> ring_;
  std::uint64_t pending_lost_ = 0;     // producer only
  std::uint64_t pending_skipped_ = 0;  // producer only: skipped_before of dropped samples
  std::atomic<std::uint64_t> lost_{0};
  std::atomic<bool> producer_finished_{false};
  std::mutex observers_mutex_;
  std::vector<SampleObserver*> observers_;
  std::vector<Entry> entries_;  // consumer's scratch, sized once
  std::vector<Sample> samples_;
  std::thread thread_;
};

}  // namespace xystage_driver
