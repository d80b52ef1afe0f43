// staircaseLevels and peakToPeak: what the Fig. 20 and Table V tests and control_bench read off the samples.
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_control/paper_experiments.h"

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
