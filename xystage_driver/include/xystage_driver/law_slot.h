// Where the control law sits in the loop, and how non-real-time threads ask the loop to change it.
// Requests (attach, detach, reset the fault latch, latch a fault seen outside the loop) go through one bounded FIFO and are served by the loop
// thread strictly in the order they were posted, at the start of a cycle: an attach followed by a reset is
// an attach and then a reset, never a reset that overwrote the attach. Each request gets its own reply.
//
// `claimed()` is what non-real-time checks look at: the law that is attached or whose attach is waiting to
// be served (so that a second attach is refused either way).
#pragma once

#include <atomic>
#include <cstdint>

#include "xystage_driver/control_law.h"
#include "xystage_driver/handoff/request_queue.h"

namespace xystage_driver {

class LawSlot {
 public:
  enum class Kind : std::uint8_t { kAttach, kDetach, kReset, kLatch };
  struct Request {
    Kind kind = Kind::kReset;
    ControlLaw* law = nullptr;
    std::uint32_t faults = 0;  ///< kLatch: the fault:: bits to latch
  };
  struct Reply {
    bool ok = false;
    std::uint32_t flags = 0;  ///< reset: the cleared bits on success, the persisting ones when refused
  };
  using Ticket = std::uint64_t;

  // ---- not real-time safe (callers serialise these among themselves) ----

  /// Queue a request; false when the queue is full (the loop has not served the earlier ones).
  bool post(Kind kind, ControlLaw* law, Ticket* ticket, std::uint32_t faults = 0) noexcept {
    if (!queue_.post(Request{kind, law, faults}, ticket)) return false;
    if (kind == Kind::kAttach) claimed_.store(law, std::memory_order_release);
    return true;
  }
  bool answered(Ticket ticket, Reply* reply) const noexcept { return queue_.answered(ticket, reply); }
  /// Take back a request the loop has not started on (false: it is being or has been answered).
  bool withdraw(Ticket ticket, const Request& request) noexcept {
    if (!queue_.withdraw(ticket)) return false;
    if (request.kind == Kind::kAttach) unclaim(request.law);
    return true;
  }
  ControlLaw* claimed() const noexcept { return claimed_.load(std::memory_order_acquire); }
  /// Forget every request and the law; only while no loop thread runs.
  void clear() noexcept {
    queue_.clear();
    law_ = nullptr;
    claimed_.store(nullptr, std::memory_order_release);
  }

  // ---- real-time safe: the thread running cycles only ----

  ControlLaw* law() const noexcept { return law_; }
  /// Requests posted and not yet served (approximate while a poster races the loop).
  std::size_t waiting() const noexcept { return queue_.size(); }
  void install(ControlLaw* law) noexcept { law_ = law; }
  /// Let go of the current law (the caller has called stopping() when due).
  void release() noexcept {
    unclaim(law_);
    law_ = nullptr;
  }
  /// Serve every waiting request in order: reply = handler(request). A refused attach gives up its claim.
  template <typename Handler>
  void serve(Handler&& handler) noexcept {
    queue_.serve([&](const Request& request) {
      const Reply reply = handler(request);
      if (request.kind == Kind::kAttach && !reply.ok) unclaim(request.law);
      return reply;
    });
  }

 private:
  void unclaim(ControlLaw* law) noexcept {
    ControlLaw* expected = law;
    if (law != nullptr) claimed_.compare_exchange_strong(expected, nullptr, std::memory_order_acq_rel);
  }

  RequestQueue<Request, Reply, 8> queue_;
  ControlLaw* law_ = nullptr;  // loop thread only
  std::atomic<ControlLaw*> claimed_{nullptr};
};

}  // namespace xystage_driver
