// Iterative learning control for repeated goals. ROS-free; nothing here runs in the 20 kHz loop.
//
// A pass plays a PreparedTrajectory whose feedforward has the learned correction c_j added (addCorrection); the
// recorded error of that pass e_j = r - y over the trajectory proper gives the next correction
//   c_{j+1} = Q (c_j + L e_j),   L = alpha / P_hat,
// P_hat the process sensitivity from an added feedforward voltage to the position: G for an open-loop
// (FEEDFORWARD) axis, G / (1 + C G) in closed loop (C the axis's PID + notches), G the plant the feedforward
// inverts. Q is a zero-phase low-pass. Both filters are applied off-line, non-causally, by DFT over the whole
// trajectory proper (like path_inversion), so their phase is zero and nothing is delayed.
//
// Robustness (checked before any pass runs): with the true P = P_hat (1 + Delta), |Delta(f)| <= the stated
// model_uncertainty, the error contracts at every frequency when |Q(f)| (|1 - alpha| + alpha |Delta(f)|) < 1;
// a filter whose bound reaches 1 at some frequency below Nyquist is refused (LearningRefused names it).
// A pass whose error grew is rolled back (the best correction is kept, alpha halved); the run stops when the
// error stops falling.
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "xystage_control/control/pid.h"
#include "xystage_control/trajectory/trajectory.h"
#include "xystage_driver/linear_plant.h"

namespace xystage_control::learning {

/// A learning filter that could amplify the error at some frequency: what() names the axis, the frequency (Hz) and
/// the bound reached there.
class LearningRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LearningOptions {
  double learning_gain = 0.5;      ///< alpha in (0, 1]: fraction of the model-inverse step taken per pass
  double q_bandwidth = 1000.0;     ///< Hz, Q-filter: full weight below, smooth roll-off to 0 at 1.25 x this
  double model_uncertainty = 0.3;  ///< relative |Delta| of the plant the filter must tolerate (the refusal check)
  int max_passes = 20;             ///< passes at most per run
  double stop_improvement = 0.02;  ///< a pass improving the RMS error by less than this fraction "stopped falling"
  int patience = 2;                ///< consecutive such passes end the run
  double rollback_growth = 0.05;   ///< a pass whose RMS error exceeds the best by this fraction is rolled back
  double max_correction = 3.0;     ///< V, |correction| at most per sample (the amplifier's range is checked too)
  /// s of rest (zeros) appended to the trajectory proper before the DFT: 0 treats it as one period (whole periods
  /// of a SINE/TRIANGLE/CIRCLE); a PATH or RASTER needs the extension (restExtension(move) picks it). Added on
  /// branch ilccore, after the interface was fixed.
  double rest_extension = 0.0;
  /// s of loop time from the last sample of a pass to the first of the next: the next pass starts at that loop
  /// index. Lockstep: exactly (the loop waits there for the pass's update); real-time: later when the update takes
  /// longer (the status says by how many samples).
  double pass_pause = 1.0;

  /// Throws xystage_params::ConfigError naming the field ("learning/learning_gain").
  void validate() const;
};

/// The learning filter of one axis (L and Q together), designed from its plant and controller.
class AxisLearningFilter {
 public:
  /// `feedback`: the axis's controller in closed loop (FEEDBACK or FEEDFORWARD_FEEDBACK); null: open loop
  /// (FEEDFORWARD). Throws LearningRefused when the robust bound reaches 1 at some frequency, std::invalid_argument
  /// for a bad plant or period.
  AxisLearningFilter(const xystage_driver::TransferFunction& plant, const PidParameters* feedback,
                     double sample_period, const LearningOptions& options);

  /// Q (correction + L error), all three of the trajectory proper's length (m for error, V otherwise).
  std::vector<double> update(const std::vector<double>& correction, const std::vector<double>& error,
                             double learning_gain) const;
  /// max over frequency of |Q| (|1 - alpha| + alpha Delta): < 1 for an accepted filter.
  double convergenceBound() const;

  // ---- added on branch ilccore (not part of the fixed interface) ----
  /// Q(f) and P_hat(e^{j 2 pi f Ts}) (m/V) of this filter, for tests and the bench.
  double q(double frequency_hz) const;
  std::complex<double> processSensitivity(double frequency_hz) const;

 private:
  xystage_driver::DiscreteStateSpace plant_;
  std::optional<PidParameters> feedback_;
  double sample_period_;
  LearningOptions options_;
  double bound_ = 0.0;
  // 1 / P_hat on the bins of the last DFT length used (update() is called with one length per run).
  mutable std::size_t cached_length_ = 0;
  mutable std::vector<std::complex<double>> inverse_;
};

struct PassRecord {
  int pass = 0;                     ///< 1-based
  AxisArray rms_error{}, max_error{};  ///< m, over the metrics window of that pass, per axis (0 for a held axis)
  bool rolled_back = false;         ///< its error grew: the next pass starts again from the best correction
  double learning_gain = 0.0;       ///< alpha used to compute the correction that pass played
};

/// The iterations of one goal: the correction of the next pass per axis, the best so far, the stop and rollback
/// rules. `filters[a]` empty for an axis that does not move.
class LearningRun {
 public:
  LearningRun(std::array<std::optional<AxisLearningFilter>, 2> filters, std::size_t samples,
              const LearningOptions& options, const std::array<std::vector<double>, 2>* initial = nullptr);

  /// V per axis, the trajectory proper's length (empty for a held axis): add to the next pass's feedforward.
  const std::array<std::vector<double>, 2>& nextCorrection() const;
  /// The pass just played with nextCorrection(): its error r - y (m) per moving axis over the whole trajectory
  /// proper, and the metrics window [window_first, window_last) inside it. Updates the next correction.
  void addPass(const std::array<std::vector<double>, 2>& error, std::size_t window_first, std::size_t window_last);
  bool finished() const;
  /// "converged: error stopped falling after pass 9", "max_passes reached", "rolled back pass 7 (+12 %)", ...
  std::string status() const;
  const std::vector<PassRecord>& history() const;
  /// The correction of the best pass so far (what is saved).
  const std::array<std::vector<double>, 2>& bestCorrection() const;

  // ---- added on branch ilccore ----
  /// Clips nextCorrection() so that `move`'s feedforward + correction stays in [output_min, output_max] on every
  /// moving axis (the amplifier's range; the 50 Hz triangle comes near it): call before addCorrection. The clipped
  /// correction is what the next update starts from (projected ILC). Returns the samples clipped.
  std::size_t limitToRange(const PreparedTrajectory& move, double output_min, double output_max);
  /// alpha the next correction was computed with (halved by each rollback).
  double learningGain() const { return alpha_; }

 private:
  void computeNext(const std::array<std::vector<double>, 2>& correction, const std::array<std::vector<double>, 2>& error);

  std::array<std::optional<AxisLearningFilter>, 2> filters_;
  std::size_t samples_;
  LearningOptions options_;
  double alpha_;
  double played_alpha_ = 0.0;
  std::array<std::vector<double>, 2> next_, best_, best_error_;
  double best_rms_ = 0.0;
  bool have_best_ = false;
  int stalls_ = 0, rollbacks_in_row_ = 0;
  bool finished_ = false;
  std::string status_ = "not started";
  std::vector<PassRecord> history_;
};

/// The filters of `move`'s moving axes (empty for a held one): closed loop with `gains[a]` unless the axis plays
/// FEEDFORWARD. `plants`: the plants the feedforward inverts (m/V). Throws LearningRefused with "axis X: " before
/// the filter's reason; std::invalid_argument for a moving axis in FEEDBACK (the law adds no feedforward there).
/// Added on branch ilccore.
std::array<std::optional<AxisLearningFilter>, 2> makeLearningFilters(
    const PreparedTrajectory& move, const std::array<xystage_driver::TransferFunction, 2>& plants,
    const std::array<PidParameters, 2>& gains, double sample_period, const LearningOptions& options);

/// LearningOptions::rest_extension for `move`: 0 for whole periods of a SINE/TRIANGLE/CIRCLE, 0.25 s otherwise.
/// Added on branch ilccore.
double restExtension(const PreparedTrajectory& move);

/// Adds `correction` (V) to the moving axes' feedforward of a move not yet handed to the loop. Throws
/// std::invalid_argument when a length does not match or the sum leaves [output_min, output_max].
void addCorrection(PreparedTrajectory& move, const std::array<std::vector<double>, 2>& correction,
                   double output_min, double output_max);

/// A stable key of a move's content (16 hex digits): a hash of its shape, modes, moving axes and its references
/// sample for sample. The same goal gives the same key after a restart; any change of the path gives another.
std::string learningKey(const PreparedTrajectory& move);

/// A learned correction as it is saved and loaded (LearnedStore).
struct LearnedCorrection {
  std::string key;
  double sample_period = 0.0;                   ///< s
  std::array<std::vector<double>, 2> correction;  ///< V, per axis (empty: held)
  std::vector<PassRecord> history;              ///< how it was learned
  std::string description;                      ///< the move's description, for people reading the file
};

/// A directory of learned corrections, one pair of files per key: <key>.yaml (key, sample_period, lengths, history,
/// description; yaml-cpp) and <key>.bin (the correction samples, float64 little-endian, X then Y). A lab reuses them
/// after a restart; a file whose key, sample period or length does not match the move is not used (why says which).
class LearnedStore {
 public:
  explicit LearnedStore(std::string directory);
  /// Writes both files (the directory is created); false with why on an I/O error. Never throws.
  bool save(const LearnedCorrection& learned, std::string* why) const;
  /// The correction saved under `key`, checked against `sample_period` and `samples` (the trajectory proper's
  /// length); nullopt with why when there is none or it does not match. Never throws.
  std::optional<LearnedCorrection> load(const std::string& key, double sample_period, std::size_t samples,
                                        std::string* why) const;
  const std::string& directory() const;

 private:
  std::string directory_;
};

}  // namespace xystage_control::learning
