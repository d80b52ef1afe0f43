// The hold a preempt puts the law in, from the action server's callback thread the moment a cancel or a newer goal
// arrives (not when the goal's thread next looks), and how long that hold took to reach the loop. ROS-free.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "xystage_control/law/trajectory_control_law.h"
#include "xystage_control/supervision/loop_link.h"

namespace xystage_control {

class PreemptHold {
 public:
  /// `law` and `link` outlive this object.
  PreemptHold(TrajectoryControlLaw* law, LoopLink* link, double sample_period)
      : law_(law), link_(link), sample_period_(sample_period) {}

  /// A move is about to play in `mode`: a preempt from now on holds in that mode; the last move's hold is forgotten.
  void arm(ControllerMode mode);
  /// The preempt hook (any thread but the loop's): the law holds from its next sample. Only the first call after
  /// arm() offers a hold (a second would replace it before the loop took it); the loop's next sample at that moment is
  /// kept for delay().
  void onPreempt();
  /// The same for a request that arrived before arm() (while the move was prepared): called right after the move was
  /// handed to the law, so that the hold replaces it; delay() then counts from that moment.
  void holdBeforePlay();
  /// "; the loop held from sample H, N samples after the server received the request (within T ms of loop time)"
  /// once the loop has taken the hold; otherwise "; no receipt-to-hold figure: <why>".
  std::string delay() const;

 private:
  TrajectoryControlLaw* law_;
  LoopLink* link_;
  double sample_period_;
  std::atomic<ControllerMode> mode_{ControllerMode::kFeedback};  // the playing move's
  mutable std::mutex mutex_;  // hook (callback thread) -> goal thread; never taken by the loop
  std::shared_ptr<const PreparedTrajectory> hold_;
  std::int64_t next_index_ = -1;  // the loop's next sample when the hook ran
  std::int64_t offered_index_ = -1;  // the loop's next sample once the hold was offered (the hook's thread may be
                                     // descheduled in between on a loaded machine: lockstep runs on meanwhile)
  bool before_play_ = false;      // the hold came from holdBeforePlay()
  void offerHold(bool before_play);
};

}  // namespace xystage_control
