// The learning side of one Trajectory goal: which correction each pass plays, what it learned, what is saved, and
// the pass loop itself behind a "play one pass" callback (PassPlayer: the action server plays the moves). ROS-free,
// through LearningRun / LearnedStore (learning/learning.h). Not real-time: runs between passes.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "xystage_control/control/pid.h"
#include "xystage_control/learning/learning.h"
#include "xystage_control/supervision/goal_supervisor.h"
#include "xystage_control/supervision/move_monitor.h"
#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

/// The goal's learning fields (Trajectory.action), SI.
struct LearningRequest {
  enum Mode : int { kFromZero = 0, kContinue = 1, kPlaySaved = 2 };
  int mode = kFromZero;
  std::int64_t passes = 0;   ///< learning_passes
  bool save = false;         ///< save_learned
  double learning_gain = 0;  ///< 0: the config's
  /// False for a goal that leaves every learning field at 0: it plays once, as without learning.
  bool active() const { return passes > 0 || mode != kFromZero || save || learning_gain != 0.0; }
};

/// What the controller's config gives every learning goal.
struct LearningSetup {
  double sample_period = 5e-5;                           ///< s
  std::vector<xystage_driver::TransferFunction> plants;  ///< x, y: the nominal plants the feedforward inverts
  PidParameterSet gains;                                 ///< in use when the goal starts
  learning::LearningOptions options;                     ///< config learning/
  std::string directory;                                 ///< config learning/directory
  double output_min = 0.0, output_max = 10.0;            ///< V, amplifier range the corrected feedforward keeps
};

/// One pass as the result reports it.
struct PassSummary {
  AxisArray rms_error{}, max_error{};  ///< m, over the metrics window (MoveResult's)
  bool learned = false;                ///< its error went into the next correction (no missing samples)
  bool rolled_back = false;
  double learning_gain = 0.0;  ///< alpha of the correction it played
  /// Samples it started after the loop index the goal fixed for it (0 in lockstep, and for the first pass).
  std::int64_t start_delay = 0;
};

/// One pass as the player played it.
struct PlayedPass {
  GoalVerdict verdict;                 ///< how the move ended: kSuccess when it played to its end by itself
  std::shared_ptr<MoveRecord> record;  ///< its samples (the per-sample error captured)
  MoveResult result;                   ///< its metrics (on kSuccess)
};

/// Whoever plays the passes' moves for LearningGoal::playPasses (the action server; a test).
struct PassPlayer {
  /// Play `move` as pass `pass` (1-based; `last`: the summary of the pass before, nullptr for the first) to its end,
  /// as any goal's move is played.
  std::function<PlayedPass(const std::shared_ptr<PreparedTrajectory>& move, int pass, const PassSummary* last)> play;
  /// Pass `pass` was played and its summary `done` recorded (log it, publish it).
  std::function<void(int pass, const PassSummary& done, const MoveRecord& record)> finished;
  /// True when a cancel or a newer goal has arrived.
  std::function<bool()> preempt_requested;
  /// The same goal built again from where the stage is now; nullptr with *why when it cannot be.
  std::function<std::shared_ptr<PreparedTrajectory>(std::string* why)> rebuild;
  /// The next pass will start at loop index `index` (its move's start_at; -1: it will not come): the law holds the
  /// loop there until it is offered (TrajectoryControlLaw::reserveStart). Optional.
  std::function<void(std::int64_t index)> reserve;
};

/// Loop index of the first sample of the pass after `played` (a pass that started and played to its end):
/// its last sample + 1 + pass_pause in samples.
std::int64_t nextPassStart(const PreparedTrajectory& played, double pass_pause, double sample_period);

class LearningGoal {
 public:
  /// The learning of `request` for `move` (the first pass, built, not yet corrected): checks the request (mode,
  /// learning_gain, the goal's mode and shape), designs the filters (LearningRefused), loads the saved correction
  /// for kContinue / kPlaySaved. nullptr with *why naming what was refused.
  static std::unique_ptr<LearningGoal> start(const LearningRequest& request, const PreparedTrajectory& move,
                                             const LearningSetup& setup, std::string* why);

  /// Adds the next pass's correction to `move` (a fresh build of the same goal). False with *why when the sum leaves
  /// the amplifier range.
  /// The correction is first clipped so that feedforward + correction stays in the amplifier's range (the core's
  /// projected update; status() counts the samples clipped).
  bool prepare(PreparedTrajectory& move, std::string* why);
  /// The pass just played to its end: its metrics `m` and its record (captured error, missing samples).
  void finishPass(const MoveRecord& record, const MoveResult& m);
  /// The pass loop: plays `move` (the first pass, prepared), then, until finished(), the goal built again from where
  /// the stage is with the next correction. A pass that does not end by itself ends the goal with its verdict; a
  /// preempt between passes cancels it; a pass that cannot be built or prepared stops the loop (the passes played
  /// stand: the goal still succeeds, status() says why it stopped). Saves when asked. Returns the goal's verdict.
  GoalVerdict playPasses(std::shared_ptr<PreparedTrajectory> move, const PassPlayer& player);
  /// No further pass: the request's passes played, the run stopped, or a saved correction played once.
  bool finished() const;
  /// Appended to status() ("; " first).
  void note(const std::string& text) { notes_ += "; " + text; }
  /// Saves the best correction when the request asks and a pass was learned from; a failure goes into status().
  void saveIfAsked();

  const std::vector<PassSummary>& passes() const { return passes_; }
  int passNumber() const { return static_cast<int>(passes_.size()) + 1; }  ///< 1-based, of the next pass
  int bestPass() const;                                                    ///< 1-based, 0 = none
  std::string status() const;
  const std::string& key() const { return key_; }
  const std::string& file() const { return file_; }

 private:
  LearningGoal(const LearningRequest& request, const LearningSetup& setup, std::string key)
      : request_(request), setup_(setup), key_(std::move(key)), store_(setup.directory) {}

  LearningRequest request_;
  LearningSetup setup_;
  std::string key_;
  learning::LearnedStore store_;
  std::string description_;
  std::size_t samples_ = 0;
  std::unique_ptr<learning::LearningRun> run_;  // null for kPlaySaved
  std::array<std::vector<double>, 2> saved_;    // kPlaySaved: the correction played
  std::vector<PassSummary> passes_;
  std::vector<int> learned_pass_;  // pass number of each entry of run_->history()
  std::string notes_;              // missing samples, save failures
  std::size_t clipped_ = 0;        // correction samples clipped to the amplifier's range
  std::string file_;
};

}  // namespace xystage_control
