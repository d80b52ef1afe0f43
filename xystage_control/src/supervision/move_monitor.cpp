#include "xystage_control/supervision/move_monitor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace xystage_control {

using xystage_driver::Sample;

namespace {
constexpr double kNoFigure = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint32_t kSaturatedBit[2] = {xystage_driver::fault::kSaturatedX, xystage_driver::fault::kSaturatedY};
}  // namespace

std::string heldOnRailNote(int axis, double rail, double window_fraction) {
  char text[160];
  if (std::isfinite(window_fraction)) {
    std::snprintf(text, sizeof text, "%s held at the %.3g V rail: not regulated (at the rail in %.1f %% of the window)",
                  axis == 0 ? "X" : "Y", rail, window_fraction * 100.0);
  } else {
    std::snprintf(text, sizeof text, "%s held at the %.3g V rail: not regulated", axis == 0 ? "X" : "Y", rail);
  }
  return text;
}

MoveRecord::MoveRecord(std::shared_ptr<const PreparedTrajectory> move, double sample_period, bool capture_error)
    : move_(std::move(move)), ts_(sample_period) {
  if (capture_error && move_->kind == PreparedTrajectory::Kind::kPlay) {
    capture_ = true;
    for (int a = 0; a < 2; ++a) {
      if (move_->moving[a]) proper_error_[a].assign(move_->properSamples(), 0.0);
    }
  }
  if (move_->shape == Shape::kStep && move_->kind == PreparedTrajectory::Kind::kPlay) {
    for (int a = 0; a < 2; ++a) {
      if (move_->moving[a]) step_positions_[a].reserve(move_->properSamples());
    }
  }
  if (move_->fast_axis >= 0) {
    line_fast_.resize(move_->trace_starts.size());
    line_slow_min_.assign(move_->trace_starts.size(), std::numeric_limits<double>::infinity());
    line_slow_max_.assign(move_->trace_starts.size(), -std::numeric_limits<double>::infinity());
  }
}

void MoveRecord::consumeLine(std::uint64_t k, const Sample& s) {
  // k: sample of the trajectory proper. The central line_fraction of trace j: [start + m, start + trace - m).
  const PreparedTrajectory& t = *move_;
  const auto& starts = t.trace_starts;
  const auto it = std::upper_bound(starts.begin(), starts.end(), k);
  if (it == starts.begin()) return;
  const std::size_t j = static_cast<std::size_t>(it - starts.begin()) - 1;
  const std::size_t margin = static_cast<std::size_t>(std::llround(0.5 * (1.0 - t.line_fraction) * t.trace_samples));
  if (k < starts[j] + margin || k >= starts[j] + t.trace_samples - margin) return;
  const int f = t.fast_axis;
  line_fast_[j].add(s.reference[f] - s.position[f]);
  const double slow_error = s.reference[1 - f] - s.position[1 - f];
  line_slow_min_[j] = std::min(line_slow_min_[j], slow_error);
  line_slow_max_[j] = std::max(line_slow_max_[j], slow_error);
}

void MoveRecord::consume(const Sample& s, std::uint64_t lost_before) {
  if (done()) return;
  const std::int64_t start = move_->start_index.load(std::memory_order_acquire);
  if (start < 0 || s.index < static_cast<std::uint64_t>(start)) return;
  const std::int64_t end = move_->end_index.load(std::memory_order_acquire);
  if (end >= 0 && s.index >= static_cast<std::uint64_t>(end)) {
    // The loop stops the law in the very sample that entered the safe state: that is a fault, not a preempt.
    const bool fault_here = s.index == static_cast<std::uint64_t>(end) && (s.flags & xystage_driver::fault::kSafeState);
    outcome_ = fault_here ? MoveOutcome::kFaulted : MoveOutcome::kInterrupted;
    return;
  }
  if (!started_) {
    started_ = true;
    start_ = static_cast<std::uint64_t>(start);
    step_initial_ = s.reference;
  } else {
    lost_ += lost_before;
  }
  if (s.flags & xystage_driver::fault::kSafeState) {
    outcome_ = MoveOutcome::kFaulted;
    return;
  }
  const PreparedTrajectory& t = *move_;
  const std::uint64_t k = s.index - start_;
  ++seen_;
  last_index_ = s.index;
  last_position_ = s.position;
  for (int a = 0; a < 2; ++a) {
    latest_error_[a] = s.reference[a] - s.position[a];
    latest_saturated_[a] = (s.flags & kSaturatedBit[a]) != 0;
    if (latest_saturated_[a]) rail_[a] = s.command[a];
  }
  if (t.kind == PreparedTrajectory::Kind::kHold) return;
  if (imager_ && k >= t.approach_samples) imager_->add(k - t.approach_samples, s);
  // The step starts from the reference held during the pre-step hold (or, without one, from where it was).
  if (t.approach_samples > 0 ? k + 1 == t.approach_samples : k == 0) {
    step_initial_ = t.approach_samples > 0 ? s.reference : s.position;
  }
  const std::uint64_t window_start = t.approach_samples + t.settling_samples;
  if (t.fast_axis >= 0 && k >= t.approach_samples) consumeLine(k - t.approach_samples, s);
  if (capture_ && k >= t.approach_samples && k < t.totalSamples()) {
    for (int a = 0; a < 2; ++a) {
      if (t.moving[a]) proper_error_[a][k - t.approach_samples] = s.reference[a] - s.position[a];
    }
    ++captured_;
  }
  if (k >= window_start && k < t.totalSamples() - t.trailing_samples) {
    if (!in_window_) {
      in_window_ = true;
      window_first_ = s.index;
    }
    window_last_ = s.index;
    ++window_seen_;
    for (int a = 0; a < 2; ++a) {
      tracking_[a].add(s.reference[a] - s.position[a]);  // a held axis too: its error is the cross-coupling
      window_saturated_[a] += latest_saturated_[a];
      if (t.moving[a] && t.shape == Shape::kStep) {
        // Step figures are read off a series at Ts: slots the loop skipped (wall-clock grid) hold the last
        // measured position (what the controller saw), so that the rise and settling times stay wall times.
        auto& p = step_positions_[a];
        const std::uint64_t gap = std::min<std::uint64_t>(s.skipped_before, s.index - window_first_);
        if (!p.empty()) p.insert(p.end(), gap, p.back());
        p.push_back(s.position[a]);
      }
    }
    if (t.shape == Shape::kCircle) {
      contour_.add(contourError(s.position[0], s.position[1], t.centre[0], t.centre[1], t.radius));
    }
  }
  if (k + 1 >= t.totalSamples()) outcome_ = MoveOutcome::kSucceeded;
}

bool MoveRecord::heldInClosedLoop(int axis) const {
  // An open-loop excitation plays its other axis's bias voltage: that axis is not regulated by design.
  return !move_->moving[axis] && move_->follows_reference;
}

std::string MoveRecord::noFigureReason() const {
  const PreparedTrajectory& t = *move_;
  if (t.kind == PreparedTrajectory::Kind::kHold) return "a hold has no metrics window";
  if (!started_) return "the loop never played the move (it was replaced before its first sample)";
  if (outcome_ == MoveOutcome::kSucceeded) return "the move's metrics window holds no sample (settling covers it)";
  const char* how = outcome_ == MoveOutcome::kFaulted ? "faulted" : "was stopped";
  char text[240];
  std::snprintf(text, sizeof text,
                "the move %s after %llu samples, before its metrics window opened (at sample %zu of the move: "
                "%.3f s of approach and %.3f s of settling)",
                how, static_cast<unsigned long long>(seen_), t.approach_samples + t.settling_samples,
                t.approach_samples * ts_, t.settling_samples * ts_);
  return text;
}

std::size_t MoveRecord::missingSamples() const {
  return capture_ ? move_->properSamples() - std::min(captured_, move_->properSamples()) : 0;
}

MoveResult MoveRecord::result() const {
  const PreparedTrajectory& t = *move_;
  MoveResult r;
  r.outcome = outcome_;
  r.trajectory_first_index = start_;
  r.window_first_index = window_first_;
  r.window_last_index = window_last_;
  r.sample_count = in_window_ ? window_seen_ : 0;
  r.samples_seen = seen_;
  r.lost_samples = lost_;
  if (!in_window_) {
    // No window is no figure, never a zero error.
    r.no_figure_reason = noFigureReason();
    r.window_start = r.window_end = kNoFigure;
    r.max_contour_error = r.rms_contour_error = kNoFigure;
    for (int a = 0; a < 2; ++a) {
      r.max_tracking_error[a] = r.rms_tracking_error[a] = r.saturated_fraction[a] = kNoFigure;
      if (t.shape == Shape::kStep && t.moving[a]) {
        r.step[a] = StepFigures{kNoFigure, kNoFigure, kNoFigure, kNoFigure, kNoFigure};
      }
    }
  } else {
    r.window_start = static_cast<double>(window_first_ - start_ - t.approach_samples) * ts_;
    r.window_end = static_cast<double>(window_last_ - start_ - t.approach_samples) * ts_;
    r.max_contour_error = contour_.max_abs;
    r.rms_contour_error = contour_.rms();
    for (int a = 0; a < 2; ++a) {
      r.max_tracking_error[a] = tracking_[a].max_abs;
      r.rms_tracking_error[a] = tracking_[a].rms();
      r.saturated_fraction[a] = static_cast<double>(window_saturated_[a]) / static_cast<double>(window_seen_);
      if (t.shape == Shape::kStep && t.moving[a] && !step_positions_[a].empty()) {
        r.step[a] = computeStepFigures(step_positions_[a].data(), step_positions_[a].size(), step_initial_[a],
                                       t.reference[a].front(), ts_);
      }
      // A held axis on a rail is not regulated: its error is no cross-coupling figure.
      if (heldInClosedLoop(a) && window_saturated_[a] > 0) {
        r.axis_note[a] = heldOnRailNote(a, rail_[a], r.saturated_fraction[a]);
        r.max_tracking_error[a] = r.rms_tracking_error[a] = kNoFigure;
      }
    }
  }
  for (std::size_t j = 0; j < line_fast_.size(); ++j) {
    r.line_first_index.push_back(start_ + t.approach_samples + t.trace_starts[j]);
    r.retrace_first_index.push_back(start_ + t.approach_samples + t.retrace_starts[j]);
    r.line_rms_error.push_back(line_fast_[j].rms());
    r.line_max_error.push_back(line_fast_[j].max_abs);
    r.line_straightness.push_back(line_fast_[j].count > 0 ? line_slow_max_[j] - line_slow_min_[j] : 0.0);
  }
  return r;
}

MoveProgress MoveRecord::progress() const {
  MoveProgress p;
  const std::size_t total = move_->kind == PreparedTrajectory::Kind::kPlay ? move_->totalSamples() : 0;
  p.progress = total > 0 ? std::min(1.0, static_cast<double>(seen_) / total) : (done() ? 1.0 : 0.0);
  p.elapsed = static_cast<double>(seen_) * ts_;
  p.error = latest_error_;
  for (int a = 0; a < 2; ++a) {
    p.max_tracking_error[a] = tracking_[a].max_abs;
    p.rms_tracking_error[a] = tracking_[a].rms();
    if (heldInClosedLoop(a) && (latest_saturated_[a] || window_saturated_[a] > 0)) {
      p.axis_note[a] = heldOnRailNote(
          a, rail_[a], window_seen_ > 0 ? static_cast<double>(window_saturated_[a]) / window_seen_ : kNoFigure);
      p.max_tracking_error[a] = p.rms_tracking_error[a] = kNoFigure;
    }
  }
  p.sample_index = last_index_;
  return p;
}

void MoveMonitor::onSamples(const Sample* samples, std::size_t count, std::uint64_t lost_before) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::size_t i = 0; i < count; ++i) {
    if (armed_) armed_->consume(samples[i], i == 0 ? lost_before : 0);
  }
  if (count > 0) {
    latest_ = samples[count - 1];
    have_latest_ = true;
  }
  changed_.notify_all();
}

void MoveMonitor::arm(std::shared_ptr<MoveRecord> record) {
  std::lock_guard<std::mutex> lock(mutex_);
  armed_ = std::move(record);
}

void MoveMonitor::disarm() {
  std::lock_guard<std::mutex> lock(mutex_);
  armed_.reset();
}

bool MoveMonitor::latest(Sample* sample) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (have_latest_) *sample = latest_;
  return have_latest_;
}

bool MoveMonitor::waitDone(const MoveRecord& record, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return record.done(); });
}

bool MoveMonitor::waitForIndex(std::uint64_t index, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return have_latest_ && latest_.index >= index; });
}

MoveProgress MoveMonitor::progress(const MoveRecord& record) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return record.progress();
}

void MoveMonitor::abandon(MoveRecord& record, MoveOutcome outcome) {
  std::lock_guard<std::mutex> lock(mutex_);
  record.abandon(outcome);
}

MoveResult MoveMonitor::result(const MoveRecord& record) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return record.result();
}

void MoveMonitor::withImager(const MoveRecord& record, const std::function<void(ScanImager&)>& f) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (record.imager()) f(*record.imager());
}

}  // namespace xystage_control
