// Sequence lock for one trivially-copyable value: one writer at a time (callers serialise writers among
// themselves), any number of readers, nobody blocks the writer. The value is kept in relaxed atomic words
// so that a torn read is a retried read, never undefined behaviour. Used for the open-loop voltage command
// (ROS thread -> loop) and the latest sample (loop -> ROS threads).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace xystage_driver {

template <typename T>
class SeqLock {
  static_assert(std::is_trivially_copyable<T>::value, "SeqLock holds trivially-copyable values only");
  static constexpr std::size_t kWords = (sizeof(T) + 7) / 8;

 public:
  explicit SeqLock(const T& initial = T{}) noexcept { store(initial); }

  // ---- real-time safe ----

  /// Writer side (one writer at a time).
  void write(const T& value) noexcept {
    const std::uint64_t seq = sequence_.load(std::memory_order_relaxed);
    sequence_.store(seq + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    store(value);
    sequence_.store(seq + 2, std::memory_order_release);
  }

  /// Up to `attempts` tries to read a consistent value; false (out untouched) when a write was in progress
  /// every time.
  bool tryRead(T* out, int attempts) const noexcept {
    for (int k = 0; k < attempts; ++k) {
      if (readOnce(out)) return true;
    }
    return false;
  }

  /// Number of completed writes so far (a reader can tell whether anything new was written).
  std::uint64_t version() const noexcept { return sequence_.load(std::memory_order_acquire) / 2; }

  // ---- not real-time safe (spins while a write is in progress) ----

  T read() const noexcept {
    T value;
    while (!readOnce(&value)) {
    }
    return value;
  }

 private:
  void store(const T& value) noexcept {
    std::uint64_t words[kWords] = {};
    std::memcpy(words, &value, sizeof(T));
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(words[i], std::memory_order_relaxed);
  }

  bool readOnce(T* out) const noexcept {
    const std::uint64_t before = sequence_.load(std::memory_order_acquire);
    if (before & 1u) return false;
    std::uint64_t words[kWords];
    for (std::size_t i = 0; i < kWords; ++i) words[i] = words_[i].load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (sequence_.load(std::memory_order_relaxed) != before) return false;
    std::memcpy(out, words, sizeof(T));
    return true;
  }

  std::atomic<std::uint64_t> sequence_{0};  // odd while a write is in progress
  std::atomic<std::uint64_t> words_[kWords];
};

}  // namespace xystage_driver
