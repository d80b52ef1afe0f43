// Bounded lock-free single-producer single-consumer ring: the hand-off of every Sample from the loop thread (producer)
// to the drain thread (consumer). Storage is allocated once in the constructor.
#pragma once

#include <atomic>
#include <cstddef>
#include <stdexcept>
#include <vector>

namespace xystage_driver {

template <typename T>
class SpscRing {
 public:
  /// Capacity is rounded up to a power of two; throws std::invalid_argument for 0.
  explicit SpscRing(std::size_t capacity) {
    if (capacity == 0) throw std::invalid_argument("SpscRing: capacity must be > 0");
    std::size_t c = 1;
    while (c < capacity) c <<= 1;
    buffer_.resize(c);
    mask_ = c - 1;
  }

  std::size_t capacity() const { return buffer_.size(); }

  // ---- producer thread only; real-time safe ----
  bool push(const T& item) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) == buffer_.size()) return false;
    buffer_[head & mask_] = item;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // ---- consumer thread only ----
  /// Moves up to `max` items into `out`; returns how many.
  std::size_t pop(T* out, std::size_t max) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t available = head_.load(std::memory_order_acquire) - tail;
    const std::size_t n = available < max ? available : max;
    for (std::size_t i = 0; i < n; ++i) out[i] = buffer_[(tail + i) & mask_];
    tail_.store(tail + n, std::memory_order_release);
    return n;
  }

  /// Items waiting (approximate when called concurrently).
  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

 private:
  std::vector<T> buffer_;
  std::size_t mask_ = 0;
  alignas(64) std::atomic<std::size_t> head_{0};  // next slot the producer writes
  alignas(64) std::atomic<std::size_t> tail_{0};  // next slot the consumer reads
};

}  // namespace xystage_driver
