// The control law the driver's 20 kHz loop calls: per axis, the prepared reference and feedforward of the
// current move, plus the PID of Eq. (44), in the mode the move asks for. Moves and gains arrive through
// RealtimeHandoff objects; update() only indexes arrays and does arithmetic.
// An axis the move does not drive holds its reference in closed loop whatever the move's mode (FEEDFORWARD becomes
// FEEDFORWARD_FEEDBACK for it), and a hold never opens a closed loop. update() raises fault::kSaturatedX/Y in the
// output's flags while an axis's output sits at its limit (output_min / output_max of its gains).
// Trigger lines (ControlOutput::triggers): GOAL_ACTIVE in every sample of a move (approach and trajectory proper),
// the move's prepared LINE_START / FRAME_START / PIXEL_CLOCK (trigger_events.h) looked up by sample, and IN_POSITION
// while a move or its final hold is active, the reference did not change since the previous sample and
// |reference - position| <= the move's in_position_tolerance on both axes (closed or open loop, not OFF), in each
// of the last in_position_dwell_samples samples.
// A move with start_at later than the sample that polls it waits, the current reference held, until that index.
// demand() tells a pausing lockstep loop whether it needs time: busy while a move plays or waits to start (or a move
// or gains wait in their hand-off), waiting for a hand-off at a reserved start index that no move has been offered
// for yet (reserveStart), idle while holding.
#pragma once

#include <array>
#include <atomic>
#include <memory>

#include "xystage_control/control/pid.h"
#include "xystage_control/law/realtime_handoff.h"
#include "xystage_control/trajectory/trajectory.h"
#include "xystage_driver/control_law.h"

namespace xystage_control {

class TrajectoryControlLaw : public xystage_driver::ControlLaw {
 public:
  /// `dc_gain`: nominal G(0) per axis in m/V (static inverse used while holding). `start_mode`: what the law does
  /// from starting() on (attachment, and the restart after a fault reset) until it gets a move: kOff keeps the
  /// voltage the loop was writing; kFeedback / kFeedforwardFeedback hold the measured position in closed loop.
  TrajectoryControlLaw(const PidParameterSet& gains, const AxisArray& dc_gain,
                       ControllerMode start_mode = ControllerMode::kOff);

  // ---- not real-time safe ----

  /// Start `move` at the next sample (it replaces whatever is playing; the replaced move's end_index is set).
  void play(std::shared_ptr<const PreparedTrajectory> move);
  /// Hold the current reference in `mode` (preempt, cancel, end of a goal). Returns the hold, whose start_index
  /// says at which sample the loop took it.
  std::shared_ptr<const PreparedTrajectory> hold(ControllerMode mode);
  /// A move will be offered to start at loop index `index` (its start_at): until one is, a lockstep loop that
  /// pauses while idle does not run that sample (demand() = kWaitForHandoff); a real-time loop runs on and the move
  /// starts late. hold() and a move taken for that index end the reservation; -1 ends it too.
  void reserveStart(std::int64_t index) { reserved_start_.store(index, std::memory_order_release); }
  /// New gains, applied bumplessly at the next sample.
  void setGains(const PidParameterSet& gains);
  const AxisArray& dcGain() const { return dc_gain_; }

  /// Generation of the newest move the loop has taken (see RealtimeHandoff::offer's return value).
  std::uint64_t acknowledgedMove() const { return moves_.acknowledged(); }
  std::uint64_t acknowledgedGains() const { return gains_.acknowledged(); }
  /// True between starting() and stopping().
  bool running() const { return running_.load(std::memory_order_acquire); }

  // ---- real-time safe (loop thread) ----
  void starting(const xystage_driver::Measurement& measurement, const AxisArray& last_command) noexcept override;
  void update(const xystage_driver::Measurement& measurement, double period,
              xystage_driver::ControlOutput& output) noexcept override;
  void stopping(const xystage_driver::Measurement& measurement) noexcept override;
  xystage_driver::TimeDemand demand(std::uint64_t next_index) const noexcept override;

 private:
  /// `move` starts later (start_at): end the active move here, hold where the reference is until then.
  void deferMove(const PreparedTrajectory* move, const xystage_driver::Measurement& m) noexcept;
  void takeNewMove(const PreparedTrajectory* move, const xystage_driver::Measurement& m) noexcept;
  void enterHold(int axis, double reference, ControllerMode mode, double measured) noexcept;
  std::uint32_t triggerLines(const PreparedTrajectory* move, bool playing, const AxisArray& previous_reference,
                             const xystage_driver::Measurement& m) noexcept;

  AxisArray dc_gain_;
  ControllerMode start_mode_;
  RealtimeHandoff<PreparedTrajectory> moves_;
  RealtimeHandoff<PidParameterSet> gains_;
  std::atomic<bool> running_{false};
  std::atomic<std::int64_t> reserved_start_{-1};  // reserveStart(); -1 = none

  // Loop-thread state.
  std::array<AxisPid, 2> pid_;
  const PreparedTrajectory* active_ = nullptr;
  const PreparedTrajectory* deferred_ = nullptr;  // taken from the hand-off, waits for its start_at
  std::size_t cursor_ = 0;       // sample of the active move about to be played
  bool finished_ = false;        // active move played to its end, now holding its last point
  AxisArray start_reference_{};  // r0: where the approach starts
  AxisArray reference_{};        // m, current reference
  AxisArray hold_reference_{};   // m, reference while holding
  AxisArray last_command_{};     // V
  std::array<ControllerMode, 2> mode_{ControllerMode::kOff, ControllerMode::kOff};
  std::uint32_t in_tolerance_samples_ = 0;  // samples in a row meeting IN_POSITION's condition
  // Hysteresis compensation of the active move's command (PreparedTrajectory::command_compensation): the inverse's
  // own state, running while compensating_, on the feedforward or (whole_command_) on feedforward + the PID's output.
  std::array<hysteresis::PlaySum, 2> inverse_{};
  std::array<bool, 2> compensating_{false, false};
  std::array<bool, 2> whole_command_{false, false};
};

}  // namespace xystage_control
