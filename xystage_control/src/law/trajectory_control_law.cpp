#include "xystage_control/law/trajectory_control_law.h"

#include <cmath>
#include <cstdint>

namespace xystage_control {

using xystage_driver::ControlOutput;
using xystage_driver::Measurement;

namespace {
bool usesFeedback(ControllerMode m) {
  return m == ControllerMode::kFeedback || m == ControllerMode::kFeedforwardFeedback;
}
bool usesFeedforward(ControllerMode m) {
  return m == ControllerMode::kFeedforward || m == ControllerMode::kFeedforwardFeedback;
}
/// An axis a move does not drive is regulated whatever the move's mode: FEEDFORWARD alone would
/// leave it open loop on the static inverse, drifting with creep, hysteresis and cross-coupling.
ControllerMode heldMode(ControllerMode m) {
  return usesFeedback(m) ? m : ControllerMode::kFeedforwardFeedback;
}
}  // namespace

TrajectoryControlLaw::TrajectoryControlLaw(const PidParameterSet& gains, const AxisArray& dc_gain,
                                           ControllerMode start_mode)
    : dc_gain_(dc_gain), start_mode_(start_mode), pid_{AxisPid(gains[0]), AxisPid(gains[1])} {
  // The gain set is taken by the loop at its first poll, so that every later change is a swap.
  gains_.offer(std::make_shared<PidParameterSet>(gains));
}

void TrajectoryControlLaw::play(std::shared_ptr<const PreparedTrajectory> move) {
  moves_.offer(std::move(move));
}

std::shared_ptr<const PreparedTrajectory> TrajectoryControlLaw::hold(ControllerMode mode) {
  reserved_start_.store(-1, std::memory_order_release);  // a hold ends whatever the goal meant to play next
  std::shared_ptr<const PreparedTrajectory> hold = makeHold(mode, dc_gain_);
  moves_.offer(hold);
  return hold;
}

void TrajectoryControlLaw::setGains(const PidParameterSet& gains) {
  gains_.offer(std::make_shared<PidParameterSet>(gains));
}

void TrajectoryControlLaw::starting(const Measurement& m, const AxisArray& last_command) noexcept {
  // Attach bumplessly: keep the voltage the loop was writing, reference = where the stage is, then the start mode
  // (OFF, or a closed-loop hold from that voltage) until a move or hold asks for something else. A move that was
  // playing before a stop is not resumed.
  active_ = nullptr;
  deferred_ = nullptr;
  finished_ = false;
  cursor_ = 0;
  in_tolerance_samples_ = 0;
  for (int a = 0; a < 2; ++a) {
    last_command_[a] = last_command[a];
    compensating_[a] = whole_command_[a] = false;
    reference_[a] = std::isfinite(m.position[a]) ? m.position[a] : 0.0;
    hold_reference_[a] = reference_[a];
    mode_[a] = ControllerMode::kOff;
  }
  bool changed = false;
  if (const PidParameterSet* g = gains_.poll(&changed); g != nullptr && changed) {
    for (int a = 0; a < 2; ++a) pid_[a].setParameters((*g)[a]);
  }
  if (start_mode_ != ControllerMode::kOff) {
    for (int a = 0; a < 2; ++a) {
      if (std::isfinite(m.position[a])) enterHold(a, reference_[a], start_mode_, m.position[a]);
    }
  }
  running_.store(true, std::memory_order_release);
}

void TrajectoryControlLaw::stopping(const Measurement& m) noexcept {
  (void)m;
  if (active_ != nullptr) active_->end_index.store(static_cast<std::int64_t>(m.index), std::memory_order_release);
  active_ = nullptr;
  deferred_ = nullptr;
  for (int a = 0; a < 2; ++a) {
    mode_[a] = ControllerMode::kOff;
    compensating_[a] = whole_command_[a] = false;
  }
  running_.store(false, std::memory_order_release);
}

void TrajectoryControlLaw::enterHold(int a, double reference, ControllerMode mode, double measured) noexcept {
  // Switch to a hold without a jump in the output: the PID's integral takes up the difference between the
  // voltage written last and the static feedforward of the held point. A hold is not compensated.
  compensating_[a] = whole_command_[a] = false;
  hold_reference_[a] = reference;
  const double ff = usesFeedforward(mode) ? reference / dc_gain_[a] : 0.0;
  if (usesFeedback(mode)) pid_[a].initialise(reference, measured, ff, last_command_[a]);
  mode_[a] = mode;
}

xystage_driver::TimeDemand TrajectoryControlLaw::demand(std::uint64_t next_index) const noexcept {
  using xystage_driver::TimeDemand;
  if (moves_.pending() || gains_.pending() || deferred_ != nullptr) return TimeDemand::kBusy;
  if (active_ != nullptr && active_->kind == PreparedTrajectory::Kind::kPlay && !finished_) return TimeDemand::kBusy;
  const std::int64_t reserved = reserved_start_.load(std::memory_order_acquire);
  if (reserved < 0) return TimeDemand::kIdle;
  return static_cast<std::int64_t>(next_index) < reserved ? TimeDemand::kBusy : TimeDemand::kWaitForHandoff;
}

void TrajectoryControlLaw::deferMove(const PreparedTrajectory* move, const Measurement& m) noexcept {
  if (active_ != nullptr) {
    active_->end_index.store(static_cast<std::int64_t>(m.index), std::memory_order_release);
    if (!finished_) {
      for (int a = 0; a < 2; ++a) enterHold(a, reference_[a], mode_[a], m.position[a]);
    }
  }
  active_ = nullptr;
  finished_ = false;
  deferred_ = move;
}

void TrajectoryControlLaw::takeNewMove(const PreparedTrajectory* move, const Measurement& m) noexcept {
  if (active_ != nullptr && active_ != move) {
    active_->end_index.store(static_cast<std::int64_t>(m.index), std::memory_order_release);
  }
  deferred_ = nullptr;
  if (move->start_at >= 0) {
    std::int64_t expected = move->start_at;  // the reservation this move was made for is served
    reserved_start_.compare_exchange_strong(expected, -1, std::memory_order_acq_rel);
  }
  active_ = move;
  cursor_ = 0;
  finished_ = false;
  move->start_index.store(static_cast<std::int64_t>(m.index), std::memory_order_release);
  for (int a = 0; a < 2; ++a) {
    // r0: the reference the axis had (or where it is, if no law was controlling it).
    start_reference_[a] = mode_[a] == ControllerMode::kOff ? m.position[a] : reference_[a];
    ControllerMode new_mode = move->mode[a];
    if (move->kind == PreparedTrajectory::Kind::kHold) {
      // A hold does not open a loop that is closed: FEEDFORWARD asked of a regulated axis keeps its feedback.
      if (new_mode == ControllerMode::kFeedforward && usesFeedback(mode_[a])) {
        new_mode = ControllerMode::kFeedforwardFeedback;
      }
      enterHold(a, start_reference_[a], new_mode, m.position[a]);
      continue;
    }
    if (!move->moving[a]) new_mode = heldMode(new_mode);
    const bool was_compensating = compensating_[a];
    compensating_[a] = move->moving[a] && usesFeedforward(new_mode) && move->command_compensation[a].has_value();
    whole_command_[a] = compensating_[a] && move->command_compensation[a]->whole_command;
    // What the PID starts from: its first output, and the feedforward it adds.
    double first_output = last_command_[a];
    double first_feedforward = usesFeedforward(new_mode) ? start_reference_[a] / dc_gain_[a] : 0.0;
    if (compensating_[a]) {
      inverse_[a] = move->command_compensation[a]->inverse;
      if (whole_command_[a] && usesFeedback(new_mode)) {
        // The inverse starts where it writes the last command again (centred at the model's effective voltage of
        // that command), and the PID's first output (before the inverse, effective volts) is that voltage.
        hysteresis::PlaySum forward = move->command_compensation[a]->forward;
        first_output = forward.settle(last_command_[a]);
        inverse_[a].settle(first_output);
      } else {
        // The inverse starts centred at the effective voltage of where the stage is: the path that brought it there
        // is unknown, and the centre of each play's band has the smallest worst-case error.
        const double compensated = inverse_[a].settle(first_feedforward);
        if (!whole_command_[a]) first_feedforward = compensated;
      }
    }
    if ((new_mode != mode_[a] || compensating_[a] || was_compensating) && usesFeedback(new_mode)) {
      // Bumpless mode switch: the first output equals the last command.
      pid_[a].initialise(start_reference_[a], m.position[a], first_feedforward, first_output);
    }
    mode_[a] = new_mode;
  }
}

void TrajectoryControlLaw::update(const Measurement& m, double period, ControlOutput& out) noexcept {
  // The PID uses the sample period it was configured with (the loop's nominal one) times the periods since the
  // previous sample, 1 + m.skipped (the same as period / Ts, without rounding a double).
  (void)period;
  const std::uint32_t periods = 1u + m.skipped;
  bool changed = false;
  if (const PidParameterSet* g = gains_.poll(&changed); g != nullptr && changed) {
    for (int a = 0; a < 2; ++a) pid_[a].setParameters((*g)[a]);
  }
  bool taken = false;
  if (const PreparedTrajectory* move = moves_.poll(&changed); move != nullptr && changed) {
    if (move->kind == PreparedTrajectory::Kind::kPlay && move->start_at > static_cast<std::int64_t>(m.index)) {
      deferMove(move, m);
    } else {
      takeNewMove(move, m);
      taken = true;
    }
  }
  if (deferred_ != nullptr && static_cast<std::int64_t>(m.index) >= deferred_->start_at) {
    takeNewMove(deferred_, m);
    taken = true;
  }

  const PreparedTrajectory* t = active_;
  const bool playing = t != nullptr && t->kind == PreparedTrajectory::Kind::kPlay && !finished_;
  // The reference is a function of the sample index (cursor = index - the move's start index): slots the loop
  // skipped to stay on the wall-clock grid advance it too, so the move keeps its wall-time schedule.
  if (playing && !taken) cursor_ += m.skipped;
  if (playing && cursor_ >= t->totalSamples()) {
    // End of the move: hold its last point (static feedforward), bumplessly.
    finished_ = true;
    for (int a = 0; a < 2; ++a) {
      const double last = t->moving[a] ? t->reference[a].back() : start_reference_[a];
      enterHold(a, last, mode_[a], m.position[a]);
    }
  }
  const bool still_playing = playing && !finished_;
  const AxisArray previous_reference = reference_;
  for (int a = 0; a < 2; ++a) {
    double reference = hold_reference_[a];
    double feedforward = reference / dc_gain_[a];
    if (still_playing) {
      if (!t->moving[a]) {
        reference = start_reference_[a];
        feedforward = reference / dc_gain_[a];
      } else if (cursor_ < t->approach_samples) {
        reference = start_reference_[a] + t->approach_blend[cursor_] * (t->first_point[a] - start_reference_[a]);
        feedforward = reference / dc_gain_[a];
      } else {
        const std::size_t k = cursor_ - t->approach_samples;
        reference = t->reference[a][k];
        feedforward = t->feedforward[a][k];
      }
    }
    const ControllerMode mode = mode_[a];
    const PidGains& limits = pid_[a].parameters().gains;
    double command = last_command_[a];
    double ff_out = 0.0;
    switch (mode) {
      case ControllerMode::kOff:
        reference = hold_reference_[a];
        break;
      case ControllerMode::kFeedback:
        command = pid_[a].update(reference, m.position[a], 0.0, periods).output;
        break;
      case ControllerMode::kFeedforwardFeedback: {
        ff_out = feedforward;
        const bool on_feedforward = compensating_[a] && !whole_command_[a] && std::isfinite(feedforward);
        command = pid_[a].update(reference, m.position[a], on_feedforward ? inverse_[a].apply(feedforward) : feedforward,
                                 periods).output;
        if (compensating_[a] && whole_command_[a] && std::isfinite(command)) command = inverse_[a].apply(command);
        break;
      }
      case ControllerMode::kFeedforward:
        ff_out = feedforward;
        if (compensating_[a] && std::isfinite(feedforward)) {
          command = inverse_[a].apply(feedforward);
        } else {
          command = std::isfinite(feedforward) ? feedforward : last_command_[a];
        }
        break;
    }
    if (compensating_[a] || mode == ControllerMode::kFeedforward)
      command = std::min(std::max(command, limits.output_min), limits.output_max);
    // SATURATED_X/Y: the law's own output sits at its limit (the driver's clamp to the same range never sees it).
    if (mode != ControllerMode::kOff && (command >= limits.output_max || command <= limits.output_min)) {
      out.flags |= a == 0 ? xystage_driver::fault::kSaturatedX : xystage_driver::fault::kSaturatedY;
    }
    reference_[a] = reference;
    last_command_[a] = command;
    out.reference[a] = reference;
    out.command[a] = command;
    out.feedforward[a] = ff_out;
    out.mode[a] = mode;
  }
  out.triggers = triggerLines(t, still_playing, previous_reference, m);
  if (still_playing) ++cursor_;
}

std::uint32_t TrajectoryControlLaw::triggerLines(const PreparedTrajectory* t, bool playing,
                                                 const AxisArray& previous_reference, const Measurement& m) noexcept {
  namespace trigger = xystage_driver::trigger;
  if (t == nullptr || t->kind != PreparedTrajectory::Kind::kPlay) {
    in_tolerance_samples_ = 0;
    return trigger::kNone;
  }
  std::uint32_t lines = trigger::kNone;
  if (playing) {
    lines |= trigger::kGoalActive;
    const std::size_t k = cursor_ - t->approach_samples;  // wraps past events.size() during the approach
    if (cursor_ >= t->approach_samples && k < t->events.size()) lines |= t->events[k];
  }
  bool within = t->in_position_tolerance > 0.0;
  for (int a = 0; a < 2 && within; ++a) {
    within = mode_[a] != ControllerMode::kOff && reference_[a] == previous_reference[a] &&
             std::abs(reference_[a] - m.position[a]) <= t->in_position_tolerance;
  }
  in_tolerance_samples_ = within ? in_tolerance_samples_ + (in_tolerance_samples_ < UINT32_MAX ? 1u : 0u) : 0u;
  return in_tolerance_samples_ >= t->in_position_dwell_samples ? lines | trigger::kInPosition : lines;
}

}  // namespace xystage_control
