#include "xystage_driver/sample_drain.h"

#include <algorithm>
#include <chrono>

namespace xystage_driver {

SampleDrain::SampleDrain(std::size_t ring_capacity, std::size_t block) : ring_(ring_capacity) {
  entries_.resize(std::max<std::size_t>(block, 1));
  samples_.resize(entries_.size());
}

SampleDrain::~SampleDrain() {
  finishThread();
}

bool SampleDrain::push(const Sample& sample) noexcept {
  Entry entry;
  entry.sample = sample;
  entry.lost_before = pending_lost_;
  if (pending_skipped_ > 0) {
    const std::uint64_t skipped = entry.sample.skipped_before + pending_skipped_;
    entry.sample.skipped_before = static_cast<std::uint32_t>(std::min<std::uint64_t>(skipped, 0xffffffffu));
    entry.sample.flags |= fault::kSamplesSkipped;
  }
  if (!ring_.push(entry)) return false;
  pending_lost_ = 0;
  pending_skipped_ = 0;
  return true;
}

void SampleDrain::drop(const Sample& sample) noexcept {
  ++pending_lost_;
  pending_skipped_ += sample.skipped_before;
  lost_.fetch_add(1, std::memory_order_relaxed);
}

void SampleDrain::addObserver(SampleObserver* observer) {
  if (observer == nullptr) return;
  std::lock_guard<std::mutex> lock(observers_mutex_);
  if (std::find(observers_.begin(), observers_.end(), observer) == observers_.end()) observers_.push_back(observer);
}

void SampleDrain::removeObserver(SampleObserver* observer) {
  std::lock_guard<std::mutex> lock(observers_mutex_);
  observers_.erase(std::remove(observers_.begin(), observers_.end(), observer), observers_.end());
}

void SampleDrain::startThread() {
  finishThread();
  producer_finished_.store(false, std::memory_order_release);
  thread_ = std::thread(&SampleDrain::drainThread, this);
}

void SampleDrain::finishThread() {
  producer_finished_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

std::size_t SampleDrain::drainOnce() {
  const std::size_t n = ring_.pop(entries_.data(), entries_.size());
  if (n == 0) return 0;
  std::lock_guard<std::mutex> lock(observers_mutex_);
  std::size_t begin = 0;
  while (begin < n) {
    // A run starts at `begin` (carrying its lost_before) and ends before the next entry that reports a
    // loss or a skip, so each observer call is a contiguous run of indices.
    std::size_t end = begin + 1;
    while (end < n && entries_[end].lost_before == 0 && entries_[end].sample.skipped_before == 0) ++end;
    for (std::size_t i = begin; i < end; ++i) samples_[i - begin] = entries_[i].sample;
    for (SampleObserver* observer : observers_) {
      observer->onSamples(samples_.data(), end - begin, entries_[begin].lost_before);
    }
    begin = end;
  }
  return n;
}

void SampleDrain::drainThread() {
  for (;;) {
    const bool finished = producer_finished_.load(std::memory_order_acquire);
    if (drainOnce() == 0) {
      if (finished) break;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  }
}

}  // namespace xystage_driver
