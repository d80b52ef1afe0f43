// Bounded FIFO of requests from non-real-time threads to the loop thread, each with its own reply, served
// strictly in the order posted. Producers must be serialised by the caller (one mutex around post/await);
// the loop thread is the only consumer. A request not yet taken by the loop can be withdrawn (the caller
// timed out); once taken it is always answered. Storage is fixed at compile time: no allocation anywhere.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace xystage_driver {

template <typename Request, typename Reply, std::size_t N = 8>
class RequestQueue {
 public:
  using Ticket = std::uint64_t;

  // ---- non-real-time producer side (callers serialise) ----

  /// Queue `request`; false when N requests are still waiting to be served.
  bool post(const Request& request, Ticket* ticket) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N) return false;
    Slot& slot = slots_[head % N];
    slot.request = request;
    slot.state.store(kPending, std::memory_order_relaxed);
    head_.store(head + 1, std::memory_order_release);
    *ticket = head;
    return true;
  }

  /// True (and the reply) once the loop has answered `ticket`. Valid until N further posts.
  bool answered(Ticket ticket, Reply* reply) const noexcept {
    const Slot& slot = slots_[ticket % N];
    if (slot.state.load(std::memory_order_acquire) != kAnswered) return false;
    *reply = slot.reply;
    return true;
  }

  /// Take back a request the loop has not started on; false when it is being (or has been) answered.
  bool withdraw(Ticket ticket) noexcept {
    int expected = kPending;
    return slots_[ticket % N].state.compare_exchange_strong(expected, kWithdrawn, std::memory_order_acq_rel);
  }

  /// Forget every request; only while no consumer runs.
  void clear() noexcept { tail_.store(head_.load(std::memory_order_relaxed), std::memory_order_release); }

  // ---- real-time consumer side (the loop thread only) ----

  /// Answer every waiting request in order: reply = handler(request). Withdrawn requests are skipped.
  template <typename Handler>
  void serve(Handler&& handler) noexcept {
    std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    for (; tail != head; ++tail) {
      Slot& slot = slots_[tail % N];
      int expected = kPending;
      if (slot.state.compare_exchange_strong(expected, kTaken, std::memory_order_acq_rel)) {
        slot.reply = handler(static_cast<const Request&>(slot.request));
        slot.state.store(kAnswered, std::memory_order_release);
      }
      tail_.store(tail + 1, std::memory_order_release);
    }
  }

  /// Requests waiting (approximate when called concurrently).
  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

 private:
  enum : int { kPending, kTaken, kAnswered, kWithdrawn };
  struct Slot {
    Request request{};
    Reply reply{};
    std::atomic<int> state{kAnswered};
  };
  std::array<Slot, N> slots_{};
  std::atomic<std::uint64_t> head_{0};  // next ticket to post
  std::atomic<std::uint64_t> tail_{0};  // next ticket to serve
};

}  // namespace xystage_driver
