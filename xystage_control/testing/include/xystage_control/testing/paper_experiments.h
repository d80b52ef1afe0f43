// The paper's control experiments, read from the one table config/experiments.yaml that experiment_suite
// (Python) reads too, and how its staircase and cross-coupling figures are read off the recorded samples:
// control_bench prints them beside the paper's numbers and the integration tests assert on them, so that the
// suite, the bench and the tests always run the same experiments. ROS-free, SI units.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "xystage_control/trajectory/trajectory.h"
#include "xystage_driver/sample.h"

namespace xystage_control {

/// The learning fields of an entry's goal (TrajectoryGoal.learning_*): an ILC row when passes > 0 or
/// mode is 2 (play the saved correction). The request plays one pass; ilc_bench learns, control_bench skips ILC rows.
struct LearningFields {
  std::int64_t passes = 0;  ///< learning_passes
  int mode = 0;             ///< learning_mode: 0 zero, 1 continue, 2 play
  bool save = false;        ///< save_learned
  double gain = 0.0;        ///< learning_gain (0: the controller's)
};

/// One entry of config/experiments.yaml (the file's header documents every key).
struct Experiment {
  std::string label;                         ///< [a-z0-9_]+, what TrajectoryGoal.label carries
  std::string reproduces;                    ///< the paper's figure or table, in words
  std::string report;                        ///< what the report takes from it: setup, resolution, step, ...
  TrajectoryRequest request;                 ///< every goal field (0 where the table says nothing)
  std::vector<TrajectoryRequest> fallbacks;  ///< tried in order when `request` is rejected as infeasible
  std::int64_t round_trips = 0;              ///< repeatability only: forward + backward passes
  LearningFields learning;                   ///< the goal's learning fields (fallbacks share them)
  bool learns() const { return learning.passes > 0 || learning.mode == 2; }
};

/// The table, validated on load.
class ExperimentTable {
 public:
  /// Throws std::invalid_argument naming the file and the key (e.g. "experiments[3] (fig21_step_5um).goal.amplitde:
  /// unknown goal field") when the file cannot be read or an entry is wrong.
  static ExperimentTable load(const std::string& path);
  /// Parses `yaml` text; `path` only names it in the errors.
  static ExperimentTable parse(const std::string& yaml, const std::string& path);

  /// The entry labelled `label`; throws std::invalid_argument naming the label and the file.
  const Experiment& at(const std::string& label) const;
  const std::vector<Experiment>& experiments() const { return experiments_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<Experiment> experiments_;
};

/// The repository's config/experiments.yaml (the path is fixed at build time: the table lives in the source tree,
/// in xystage_bringup's config/).
std::string defaultExperimentsFile();

/// `request` as one line "type=sine axes=1 mode=2 target=a,b ..." with every field at full precision (%.17g): what
/// `control_bench --list-experiments` prints and the Python test compares with its own reading of the table.
std::string formatRequest(const TrajectoryRequest& request);

/// "learning_passes=.. learning_mode=.. save_learned=0|1 learning_gain=.." (%.17g), for the same check.
std::string formatLearning(const LearningFields& learning);

/// Peak-to-peak position of each axis over samples[first ..]: Table V's closed-loop cross-coupling is Y's over X's,
/// from `first` = the end of the approach and settling cycles. Throws std::invalid_argument when nothing is left.
AxisArray peakToPeak(const std::vector<xystage_driver::Sample>& samples, std::size_t first);

/// Mean and standard deviation of one staircase level.
struct LevelStatistics {
  double mean = 0.0;     ///< m
  double std_dev = 0.0;  ///< m
};

/// The X position over the last half of each of `levels` dwells of `dwell` samples, the first dwell starting at
/// sample `first` (the end of the approach): the half after each step's transient, where Fig. 20 reads the level.
/// Throws std::invalid_argument when `samples` ends before the last dwell or `dwell` is below 2.
std::vector<LevelStatistics> staircaseLevels(const std::vector<xystage_driver::Sample>& samples, std::size_t first,
                                             std::size_t dwell, std::size_t levels);

}  // namespace xystage_control
