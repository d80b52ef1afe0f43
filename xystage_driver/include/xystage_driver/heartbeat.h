// The sample loop's heartbeat for the comedi guard: a counter in a small shared-memory file
// that ComediDevice::write() bumps every cycle (one relaxed atomic store: no syscall, no lock) and a separate
// guard process watches; when it stops for the guard's timeout, the guard writes the rest voltage itself.
// A clean close marks the block closed, so that a driver that stopped (and ramped to rest) is left alone.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

namespace xystage_driver {

/// The shared block; fixed layout, lock-free atomics (a second process maps the same file).
struct HeartbeatBlock {
  std::uint32_t magic;
  std::uint32_t version;
  std::atomic<std::uint64_t> counter;  ///< cycles written since the device opened
  std::atomic<std::uint32_t> state;    ///< HeartbeatState
  std::atomic<std::int32_t> pid;       ///< process that owns the loop
};

enum class HeartbeatState : std::uint32_t { kNone = 0, kRunning = 1, kClosed = 2 };

/// Where a device file's heartbeat lives: /dev/shm/xystage_heartbeat_<basename of the device file>.
std::string defaultHeartbeatFile(const std::string& device_file);

/// Maps (creating it if needed) a heartbeat file; the loop's and the guard's side both hold one.
class HeartbeatMapping {
 public:
  HeartbeatMapping() = default;
  ~HeartbeatMapping() { unmap(); }
  HeartbeatMapping(const HeartbeatMapping&) = delete;
  HeartbeatMapping& operator=(const HeartbeatMapping&) = delete;

  // ---- not real-time safe ----
  /// False and why (naming the file) when it cannot be created or mapped.
  bool map(const std::string& path, std::string* why_not);
  void unmap() noexcept;
  bool mapped() const noexcept { return block_ != nullptr; }
  /// The loop's side: mark running with this process's pid (the counter continues from where it was).
  void markRunning() noexcept;
  /// The loop's side on a clean close.
  void markClosed() noexcept;

  // ---- real-time safe ----
  /// One relaxed store: the loop's beat.
  void beat() noexcept {
    if (block_) block_->counter.store(++beats_, std::memory_order_relaxed);
  }
  std::uint64_t counter() const noexcept { return block_ ? block_->counter.load(std::memory_order_relaxed) : 0; }
  HeartbeatState state() const noexcept {
    return block_ ? static_cast<HeartbeatState>(block_->state.load(std::memory_order_relaxed)) : HeartbeatState::kNone;
  }
  std::int32_t pid() const noexcept { return block_ ? block_->pid.load(std::memory_order_relaxed) : 0; }

 private:
  HeartbeatBlock* block_ = nullptr;
  std::uint64_t beats_ = 0;
};

/// The guard's decision, a pure function of what it polls (tested without processes).
class HeartbeatWatch {
 public:
  enum class Event { kNone, kArmed, kLost, kResumed, kClosed };
  /// `timeout`: s without a new beat after which a running loop counts as gone.
  explicit HeartbeatWatch(double timeout) : timeout_(timeout) {}
  /// Feed one poll at wall time `now` (s). Armed only once the counter moves while the block says running (a
  /// stale block left by a killed process does not arm it); kLost once per loss; kResumed when beats return.
  Event update(std::uint64_t counter, HeartbeatState state, double now);
  bool armed() const { return armed_; }
  bool lost() const { return lost_; }
  /// s between the last beat seen and the poll that declared the loss (for the log).
  double lastSilence() const { return silence_; }

 private:
  double timeout_;
  bool seen_ = false, armed_ = false, lost_ = false;
  std::uint64_t last_counter_ = 0;
  double last_change_ = 0.0, silence_ = 0.0;
};

}  // namespace xystage_driver
