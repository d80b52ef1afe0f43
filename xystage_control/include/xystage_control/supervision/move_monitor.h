// Metrics of a move taken from the loop's full-rate sample stream (SampleObserver, non-real-time drain
// thread): what the stage really did, in the window the result states.
#pragma once

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "xystage_control/imaging/scan_imager.h"
#include "xystage_control/supervision/metrics.h"
#include "xystage_control/trajectory/trajectory.h"
#include "xystage_driver/control_law.h"

namespace xystage_control {

enum class MoveOutcome : std::uint8_t { kRunning, kSucceeded, kInterrupted, kFaulted };

/// Everything the Trajectory action's result carries, in SI units.
struct MoveResult {
  MoveOutcome outcome = MoveOutcome::kRunning;
  std::uint64_t trajectory_first_index = 0;
  std::uint64_t window_first_index = 0;
  std::uint64_t window_last_index = 0;
  double window_start = 0.0;  ///< s from the start of the trajectory proper
  double window_end = 0.0;    ///< s
  std::uint64_t sample_count = 0;  ///< samples in the window (indices skipped by the real-time loop not counted)
  std::uint64_t samples_seen = 0;  ///< of the whole move
  std::uint64_t lost_samples = 0;
  AxisArray max_tracking_error{};  ///< m, over the window, every axis: a held axis's is its cross-coupling error
  AxisArray rms_tracking_error{};  ///< m; NaN with no window, or for a held axis that was not regulated (axis_note)
  double max_contour_error = 0.0;
  double rms_contour_error = 0.0;
  std::array<StepFigures, 2> step{};  ///< STEP, moving axes only (all zero for a held axis)
  /// Why there is no figure at all ("" when the window holds samples): every error figure is then NaN.
  std::string no_figure_reason;
  /// Fraction (0..1) of the window's samples in which the axis's output sat at an amplifier limit (NaN: no window).
  AxisArray saturated_fraction{};
  /// "" or why the axis has no tracking figure: "Y held at the 0 V rail: not regulated ..." (its MTE/RMSTE are NaN).
  std::array<std::string, 2> axis_note;
  // RASTER, one entry per line (empty otherwise): loop indices where its trace and retrace start, and the fast
  // axis's errors and the slow axis's straightness (max - min of its error) over the central part of the trace.
  std::vector<std::uint64_t> line_first_index;
  std::vector<std::uint64_t> retrace_first_index;
  std::vector<double> line_rms_error;     ///< m
  std::vector<double> line_max_error;     ///< m
  std::vector<double> line_straightness;  ///< m
};

struct MoveProgress {
  double progress = 0.0;  ///< 0..1 of approach + trajectory
  double elapsed = 0.0;   ///< s of loop time since the move started
  AxisArray error{};      ///< m, latest reference - position
  AxisArray max_tracking_error{};
  AxisArray rms_tracking_error{};
  std::uint64_t sample_index = 0;
  /// As in MoveResult: a held axis whose output sits at a rail (now, or in the window so far) is not regulated; its
  /// running MTE/RMSTE are then NaN.
  std::array<std::string, 2> axis_note;
};

/// The note of a held axis that is not regulated: "Y held at the 0 V rail: not regulated" plus, when given, how much
/// of the window it spent there. `rail`: V, the output it sat at.
std::string heldOnRailNote(int axis, double rail, double window_fraction);

/// Metrics of one move. Fed in index order; decides from the move's start_index/end_index (set by the loop
/// thread before it produced those samples) which samples belong to it.
class MoveRecord {
 public:
  /// `capture_error`: also keep r - y of every sample of the trajectory proper per moving axis (a learning pass,
  /// learning.h); the arrays are allocated here, so that consume() only writes into them.
  MoveRecord(std::shared_ptr<const PreparedTrajectory> move, double sample_period, bool capture_error = false);

  /// Not real-time safe (the step record may grow).
  void consume(const xystage_driver::Sample& sample, std::uint64_t lost_before);
  bool done() const { return outcome_ != MoveOutcome::kRunning; }
  MoveResult result() const;
  MoveProgress progress() const;
  const PreparedTrajectory& move() const { return *move_; }
  /// With capture_error: r - y (m) per moving axis at each sample k of the trajectory proper (empty for a held axis;
  /// 0 where no sample came), and how many of its samples never came (the loop skipped or the drain dropped them).
  const std::array<std::vector<double>, 2>& properError() const { return proper_error_; }
  std::size_t missingSamples() const;
  /// m, the position of the latest sample of the move recorded (its last one once done()); a fixed point in the
  /// run to build a following move from, where "the latest sample now" depends on when one asks.
  const AxisArray& lastPosition() const { return last_position_; }
  /// Image the move's samples of the trajectory proper (`imager`'s lines count them): set before the record is armed;
  /// the images are allocated by then, so that consume() only adds to them.
  void attachImager(std::unique_ptr<ScanImager> imager) { imager_ = std::move(imager); }
  /// nullptr when no image was asked for. Read it through MoveMonitor::withImager while the record is armed.
  ScanImager* imager() const { return imager_.get(); }
  /// Mark the move ended by the caller (e.g. the loop stopped) with what was recorded so far.
  void abandon(MoveOutcome outcome) {
    if (outcome_ == MoveOutcome::kRunning) outcome_ = outcome;
  }

 private:
  std::shared_ptr<const PreparedTrajectory> move_;
  double ts_;
  MoveOutcome outcome_ = MoveOutcome::kRunning;
  std::uint64_t start_ = 0, last_index_ = 0, seen_ = 0, lost_ = 0;
  bool started_ = false;
  bool in_window_ = false;
  std::uint64_t window_first_ = 0, window_last_ = 0;
  std::uint64_t window_seen_ = 0;  // samples in the window (fewer than its index span when the loop skipped slots)
  std::array<ErrorAccumulator, 2> tracking_{};
  ErrorAccumulator contour_;
  AxisArray latest_error_{};
  AxisArray last_position_{};
  // Saturation of each axis's output: in the window (count) and in the latest sample, and the rail it sat at (V).
  std::array<std::uint64_t, 2> window_saturated_{};
  std::array<bool, 2> latest_saturated_{};
  AxisArray rail_{};
  bool heldInClosedLoop(int axis) const;
  std::string noFigureReason() const;
  AxisArray step_initial_{};
  std::array<std::vector<double>, 2> step_positions_;
  // RASTER lines (sized by the constructor, so consume() only indexes).
  std::vector<ErrorAccumulator> line_fast_;
  std::vector<double> line_slow_min_, line_slow_max_;
  // capture_error: per-sample error of the trajectory proper (sized by the constructor) and the samples written.
  bool capture_ = false;
  std::array<std::vector<double>, 2> proper_error_;
  std::size_t captured_ = 0;
  std::unique_ptr<ScanImager> imager_;
  void consumeLine(std::uint64_t k, const xystage_driver::Sample& s);
};

/// The observer registered with the loop: keeps the latest sample and feeds the armed MoveRecord.
class MoveMonitor : public xystage_driver::SampleObserver {
 public:
  void onSamples(const xystage_driver::Sample* samples, std::size_t count, std::uint64_t lost_before) override;

  void arm(std::shared_ptr<MoveRecord> record);
  void disarm();
  /// Latest sample seen; false when none has arrived yet.
  bool latest(xystage_driver::Sample* sample) const;
  /// Wait until `record` is done or `timeout` passes; true when done.
  bool waitDone(const MoveRecord& record, std::chrono::milliseconds timeout);
  /// Wait until a sample with index >= `index` has been seen.
  bool waitForIndex(std::uint64_t index, std::chrono::milliseconds timeout);
  MoveProgress progress(const MoveRecord& record) const;
  /// MoveRecord::abandon under the monitor's lock (the drain thread may be feeding the record).
  void abandon(MoveRecord& record, MoveOutcome outcome);
  MoveResult result(const MoveRecord& record) const;
  /// Calls `f` with the record's images under the monitor's lock (the drain thread adds to them); not when the record
  /// has none.
  void withImager(const MoveRecord& record, const std::function<void(ScanImager&)>& f);

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::shared_ptr<MoveRecord> armed_;
  xystage_driver::Sample latest_{};
  bool have_latest_ = false;
};

}  // namespace xystage_control
