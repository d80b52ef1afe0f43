// The experiments table (config/experiments.yaml) as the C++ side reads it, and staircaseLevels and peakToPeak: what
// the Fig. 20 and Table V tests and control_bench read off the samples.
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_control/testing/paper_experiments.h"

using namespace xystage_control;

namespace {
// `levels` dwells of `dwell` samples after `first` samples at 0: each dwell's first half at -1 m (the transient to
// be skipped), its second half alternating level +- 0.5 nm.
std::vector<xystage_driver::Sample> staircase(std::size_t first, std::size_t dwell, std::size_t levels) {
  std::vector<xystage_driver::Sample> samples(first + levels * dwell);
  for (std::size_t level = 0; level < levels; ++level)
    for (std::size_t k = 0; k < dwell; ++k)
      samples[first + level * dwell + k].position[0] =
          k < dwell / 2 ? -1.0 : 15e-6 + 3e-9 * level + (k % 2 == 0 ? 0.5e-9 : -0.5e-9);
  return samples;
}
}  // namespace

TEST(StaircaseLevels, AveragesTheLastHalfOfEachDwell) {
  const auto levels = staircaseLevels(staircase(7, 12, 4), 7, 12, 4);
  ASSERT_EQ(levels.size(), 4u);
  for (std::size_t level = 0; level < 4; ++level) {
    EXPECT_NEAR(levels[level].mean, 15e-6 + 3e-9 * level, 1e-15) << "level " << level;
    EXPECT_NEAR(levels[level].std_dev, 0.5e-9, 1e-13) << "level " << level;  // sqrt(E[x^2] - mean^2) at 15 um
  }
}

TEST(PeakToPeak, SpansEachAxisFromTheFirstSampleAskedFor) {
  std::vector<xystage_driver::Sample> samples(5);
  const double x[] = {-9.0, 2e-6, 5e-6, 3e-6, 4e-6}, y[] = {9.0, 1e-9, 0.0, 2e-9, 1e-9};
  for (std::size_t k = 0; k < 5; ++k) samples[k].position = {x[k], y[k]};
  const AxisArray pp = peakToPeak(samples, 1);  // sample 0 (the approach) is left out
  EXPECT_DOUBLE_EQ(pp[0], 3e-6);
  EXPECT_DOUBLE_EQ(pp[1], 2e-9);
  EXPECT_THROW(peakToPeak(samples, 5), std::invalid_argument);
}

TEST(StaircaseLevels, RefusesSamplesThatEndBeforeTheLastDwell) {
  const auto samples = staircase(7, 12, 4);
  EXPECT_THROW(staircaseLevels(samples, 7, 12, 5), std::invalid_argument);
  EXPECT_THROW(staircaseLevels(samples, 0, 1, 4), std::invalid_argument);
  EXPECT_NO_THROW(staircaseLevels(samples, 7, 12, 4));
}

namespace {
const char* const kSmallTable = R"(
experiments:
  - label: a_circle
    reproduces: "Fig. 26"
    report: circle
    goal: {type: circle, axes: xy, mode: ff+fb, offset: [18.6e-6, 18.3e-6], amplitude: 10.0e-6, speed: 251.2e-6,
           cycles: 9, settling_cycles: 4}
    fallbacks:
      - {amplitude: 7.5e-6, speed: 0.0, frequency: 4.0}
  - label: passes
    reproduces: "Fig. 23"
    report: repeatability
    goal: {type: staircase, axes: x, mode: fb, target: [5.0e-6, 20.5e-6], step_height: 2.0e-6, step_count: 14,
           step_dwell: 0.1}
    round_trips: 20
)";

// The error `yaml` gets from the reader ("" when it is accepted).
std::string refusal(const std::string& yaml) {
  try {
    ExperimentTable::parse(yaml, "bad.yaml");
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}
}  // namespace

TEST(ExperimentTable, ReadsEveryGoalFieldAndFallbacksOverrideOnlyWhatTheyName) {
  const ExperimentTable t = ExperimentTable::parse(kSmallTable, "small.yaml");
  ASSERT_EQ(t.experiments().size(), 2u);
  const Experiment& c = t.at("a_circle");
  EXPECT_EQ(c.report, "circle");
  EXPECT_EQ(c.request.type, static_cast<int>(Shape::kCircle));
  EXPECT_EQ(c.request.axes, 3);
  EXPECT_EQ(c.request.mode, static_cast<int>(ControllerMode::kFeedforwardFeedback));
  EXPECT_EQ(c.request.offset[0], 18.6e-6);
  EXPECT_EQ(c.request.offset[1], 18.3e-6);
  EXPECT_EQ(c.request.speed, 251.2e-6);
  EXPECT_EQ(c.request.cycles, 9);
  EXPECT_EQ(c.request.settling_cycles, 4);
  EXPECT_EQ(c.request.frequency, 0.0);  // not in the table: the message's 0
  ASSERT_EQ(c.fallbacks.size(), 1u);
  EXPECT_EQ(c.fallbacks[0].amplitude, 7.5e-6);
  EXPECT_EQ(c.fallbacks[0].speed, 0.0);
  EXPECT_EQ(c.fallbacks[0].frequency, 4.0);
  EXPECT_EQ(c.fallbacks[0].offset, c.request.offset);  // inherited
  EXPECT_EQ(c.fallbacks[0].cycles, 9);
  const Experiment& p = t.at("passes");
  EXPECT_EQ(p.round_trips, 20);
  EXPECT_EQ(p.request.step_count, 14);
  EXPECT_EQ(p.request.target[0], 5e-6);
  EXPECT_THROW(t.at("no_such_label"), std::invalid_argument);
}

TEST(ExperimentTable, RefusesWrongEntriesNamingTheFileAndTheKey) {
  const std::string good = "  - {label: s, reproduces: x, report: sine, goal: {type: sine, axes: x, mode: fb}}\n";
  EXPECT_EQ(refusal("experiments:\n" + good), "");
  EXPECT_EQ(
      refusal("experiments:\n" + good +
              "  - {label: t, reproduces: x, report: sine, goal: {type: sine, axes: x, mode: fb, amplitde: 1}}\n"),
      "bad.yaml: experiments[1] (t).goal.amplitde: unknown goal field (see xystage_msgs/action/Trajectory.action)");
  EXPECT_NE(refusal("experiments:\n  - {label: t, report: sine, goal: {type: sine, axes: x}}\n")
                .find("experiments[0] (t).goal.mode: is missing"),
            std::string::npos);
  EXPECT_NE(refusal("experiments:\n" + good + good).find("experiments[1].label: 's' appears twice"), std::string::npos);
  EXPECT_NE(refusal("experiments:\n  - {label: t, report: sine, goal: {type: sine, axes: x, mode: fb, cycles: 2.5}}\n")
                .find("experiments[0] (t).goal.cycles: '2.5' must be an integer"),
            std::string::npos);
  EXPECT_NE(refusal("experiments:\n  - {label: t, report: sine, goal: {type: sine, axes: x, mode: fb, offset: [1]}}\n")
                .find("goal.offset: must be a list [x, y] in m"),
            std::string::npos);
  EXPECT_NE(refusal("experiments:\n  - {label: T, report: sine, goal: {type: sine, axes: x, mode: fb}}\n")
                .find("experiments[0].label: 'T' must be [a-z0-9_]+"),
            std::string::npos);
  EXPECT_NE(refusal("experiments:\n  - {label: t, report: plot, goal: {type: sine, axes: x, mode: fb}}\n")
                .find("report: 'plot'"),
            std::string::npos);
  EXPECT_NE(refusal("experiments:\n  - {label: t, report: sine, goal: {type: sine, axes: z, mode: fb}}\n")
                .find("goal.axes: 'z' must be one of x, xy, y"),
            std::string::npos);
  EXPECT_NE(refusal("experiment: []\n").find("needs a list 'experiments'"), std::string::npos);
}

TEST(ExperimentTable, TheRepositorysTableHoldsThePapersTableViSine) {
  // config/experiments.yaml, the file experiment_suite reads (tests/test_experiments.py checks that the Python side
  // reads every field of every entry as this side does).
  const ExperimentTable t = ExperimentTable::load(defaultExperimentsFile());
  const TrajectoryRequest& r = t.at("table6_sine_10hz_ffb").request;
  EXPECT_EQ(r.type, static_cast<int>(Shape::kSine));
  EXPECT_EQ(r.axes, kAxisMaskX);
  EXPECT_EQ(r.mode, static_cast<int>(ControllerMode::kFeedforwardFeedback));
  EXPECT_EQ(r.amplitude, 2.5e-6);  // 5 um peak-to-peak, Table VI
  EXPECT_EQ(r.frequency, 10.0);
  EXPECT_EQ(r.cycles - r.settling_cycles, 5);
  EXPECT_EQ(t.at("table6_sine_10hz_ffb").report, "sine");
  for (const char* label : {"setup_centre", "fig20_staircase_3nm", "fig21_step_hold", "fig21_step_5um",
                            "fig23_repeatability", "table6_sine_1hz_fb", "table6_sine_1hz_ffb", "table6_sine_10hz_fb",
                            "fig26_circle_62um_s", "fig26_circle_502um_s", "table5_cross_coupling"})
    EXPECT_NO_THROW(t.at(label)) << label;
  EXPECT_THROW(ExperimentTable::load("/nonexistent/experiments.yaml"), std::invalid_argument);
}

TEST(ExperimentTable, ReadsTheLearningFieldsOfAnIlcRowAndRefusesWrongOnes) {
  // Issue 14: an ILC row's goal carries learning_passes / learning_mode / save_learned / learning_gain; the request
  // (one pass) is that of the plain goal, the fields sit beside it (Experiment::learning).
  const ExperimentTable t = ExperimentTable::parse(
      "experiments:\n"
      "  - {label: plain, reproduces: x, report: sine, goal: {type: sine, axes: x, mode: ff+fb, frequency: 10.0}}\n"
      "  - {label: ilc, reproduces: x, report: sine, goal: {type: sine, axes: x, mode: ff+fb, frequency: 10.0,\n"
      "     learning_passes: 15, learning_mode: continue, save_learned: true, learning_gain: 0.25}}\n"
      "  - {label: loop, reproduces: x, report: hysteresis, goal: {type: triangle, axes: x, mode: ff}}\n",
      "ilc.yaml");
  const Experiment& ilc = t.at("ilc");
  EXPECT_TRUE(ilc.learns());
  EXPECT_EQ(ilc.learning.passes, 15);
  EXPECT_EQ(ilc.learning.mode, 1);
  EXPECT_TRUE(ilc.learning.save);
  EXPECT_EQ(ilc.learning.gain, 0.25);
  EXPECT_EQ(formatRequest(ilc.request), formatRequest(t.at("plain").request));
  EXPECT_FALSE(t.at("plain").learns());
  EXPECT_EQ(t.at("loop").report, "hysteresis");
  const std::string head = "experiments:\n  - {label: t, report: sine, goal: {type: sine, axes: x, mode: ff+fb, ";
  EXPECT_NE(refusal(head + "learning_mode: sometimes}}\n").find("goal.learning_mode: 'sometimes' must be one of"),
            std::string::npos);
  EXPECT_NE(refusal(head + "learning_passes: -1}}\n").find("goal.learning_passes: must be >= 0"), std::string::npos);
  EXPECT_NE(refusal(head + "save_learned: maybe}}\n").find("goal.save_learned: must be true or false"),
            std::string::npos);
  // the repository's table: the ILC rows learn, the rows they learn from do not
  const ExperimentTable repo = ExperimentTable::load(defaultExperimentsFile());
  EXPECT_TRUE(repo.at("ilc_sine_10hz_ffb").learns());
  EXPECT_EQ(repo.at("ilc_sine_10hz_ffb").learning.passes, 15);
  EXPECT_FALSE(repo.at("table6_sine_10hz_ffb").learns());
}
