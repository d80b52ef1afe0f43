// The named hand-off through which the non-real-time side gives the loop thread a whole, immutable object
// (a prepared trajectory, a gain set): the non-RT side builds it and publishes a pointer; the loop thread
// swaps the pointer in. Lock-free and allocation-free on the loop side; the non-RT side owns every object
// and frees one only after the loop has acknowledged a newer one, so the loop never sees freed memory.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>

namespace xystage_control {

template <class T>
class RealtimeHandoff {
 public:
  RealtimeHandoff() = default;
  RealtimeHandoff(const RealtimeHandoff&) = delete;
  RealtimeHandoff& operator=(const RealtimeHandoff&) = delete;
  /// Only once the loop no longer polls (law detached).
  ~RealtimeHandoff() {
    for (Node* node : owned_) delete node;
  }

  // ---- not real-time safe (any non-RT thread) ----

  /// Publish `object`; it replaces an earlier one that the loop has not taken yet. Returns its generation.
  std::uint64_t offer(std::shared_ptr<const T> object) {
    std::lock_guard<std::mutex> lock(owner_mutex_);
    collectGarbage();
    Node* node = new Node{++last_generation_, std::move(object)};
    owned_.push_back(node);
    Node* superseded = pending_.exchange(node, std::memory_order_acq_rel);
    if (superseded != nullptr) forget(superseded);  // the loop never saw it
    return node->generation;
  }

  /// Generation of the newest object the loop has taken (0 before the first).
  std::uint64_t acknowledged() const { return acknowledged_.load(std::memory_order_acquire); }

  // ---- real-time safe (the loop thread only) ----

  /// Newest published object, or nullptr before the first; `changed` is set when this call swapped it in.
  const T* poll(bool* changed = nullptr) noexcept {
    Node* node = pending_.exchange(nullptr, std::memory_order_acq_rel);
    if (changed != nullptr) *changed = node != nullptr;
    if (node != nullptr) {
      current_ = node;
      acknowledged_.store(node->generation, std::memory_order_release);
    }
    return current_ != nullptr ? current_->object.get() : nullptr;
  }
  /// True when an object waits to be taken by the next poll().
  bool pending() const noexcept { return pending_.load(std::memory_order_acquire) != nullptr; }
  /// The object poll() returned last, without looking for a newer one.
  const T* current() const noexcept { return current_ != nullptr ? current_->object.get() : nullptr; }

 private:
  struct Node {
    std::uint64_t generation;
    std::shared_ptr<const T> object;
  };

  // Objects older than the acknowledged one can no longer be in the loop's hands.
  void collectGarbage() {
    const std::uint64_t ack = acknowledged_.load(std::memory_order_acquire);
    while (!owned_.empty() && owned_.front()->generation < ack) {
      delete owned_.front();
      owned_.pop_front();
    }
  }
  void forget(Node* node) {
    for (auto it = owned_.begin(); it != owned_.end(); ++it) {
      if (*it == node) {
        owned_.erase(it);
        break;
      }
    }
    delete node;
  }

  std::mutex owner_mutex_;  // between non-RT callers only; the loop never takes it
  std::deque<Node*> owned_;
  std::uint64_t last_generation_ = 0;
  std::atomic<Node*> pending_{nullptr};
  std::atomic<std::uint64_t> acknowledged_{0};
  Node* current_ = nullptr;  // loop thread only
};

}  // namespace xystage_control
