// Tier-2 tests of PATH and RASTER on the simulator in-process (SimulatedSession): the non-causal feedforward
// drives the ideal plant along a user path like the SINE goal's feedforward does, and a raster's per-line metrics
// are those of the samples the loop produced.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "xystage_control/testing/simulated_session.h"
#include "xystage_control/trajectory/raster_trajectory.h"

using namespace xystage_control;
using xystage_driver::SimulatorConfig;

namespace {
constexpr double kTs = 5e-5;
constexpr double kQuantisationBound = 0.7e-9;  // m: ADC LSB/2 0.38 nm + DAC rounding through Gxx 0.28 nm
constexpr double kSameSample = 1e-15;          // m: our arithmetic and MoveRecord's on the same samples

TrajectoryRequest sine10Hz() {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kSine);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(ControllerMode::kFeedforward);
  r.offset = {20.5e-6, 20.5e-6};
  r.amplitude = 2.5e-6;
  r.frequency = 10.0;
  r.cycles = 15;
  r.settling_cycles = 10;
  return r;
}
}  // namespace

TEST(PathOnSimulator, TwentyKilohertzSinePathWithFeedforwardAloneTracksLikeTheSineGoal) {
  // Given the ideal simulator with its 16-bit DAC/ADC and the Table VI sine as a PATH of its own samples (15.25
  // periods, ending on a crest), FF only, the same 1 s settling: the error is quantisation-bound like the SINE's.
  SimulatorConfig ideal = SimulatorConfig::ideal();
  const PidParameterSet gains = defaultGainSet(ideal.nominal, kTs);
  const TrajectorySettings settings;
  const TrajectoryBuilder b(settings, {InverseModel(ideal.nominal[0], kTs), InverseModel(ideal.nominal[1], kTs)});
  TrajectoryRequest longer = sine10Hz();
  longer.cycles = 16;
  std::string why;
  const auto sine = b.build(longer, longer.offset, &why);
  ASSERT_TRUE(sine) << why;
  TrajectoryRequest path;
  path.type = static_cast<int>(Shape::kPath);
  path.axes = kAxisMaskX;
  path.mode = static_cast<int>(ControllerMode::kFeedforward);
  path.path_x.assign(sine->reference[0].begin(), sine->reference[0].begin() + static_cast<long>(15.25 / 10.0 / kTs));
  path.path_settling_time = 1.0;
  SimulatedSession session(ideal, gains, settings);
  const auto o = session.move(path);
  ASSERT_TRUE(o.accepted) << o.why_not;
  EXPECT_LT(o.result.max_tracking_error[0], kQuantisationBound);
  EXPECT_NEAR(o.result.window_start, 1.0 + settings.path_preview, kTs);
  SimulatedSession reference(ideal, gains, settings);
  const auto s = reference.move(sine10Hz());
  ASSERT_TRUE(s.accepted) << s.why_not;
  EXPECT_NEAR(o.result.rms_tracking_error[0], s.result.rms_tracking_error[0], 0.05e-9);
}

TEST(RasterOnSimulator, PerLineMetricsAreThoseOfTheRecordedSamples) {
  SimulatorConfig sim;  // every effect on
  const PidParameterSet gains = defaultGainSet(sim.nominal, kTs);
  const TrajectoryRequest r = rasterRequest(1, 10.0, 4, {16e-6, 8.3e-6}, {3e-6, 20e-6});
  SimulatedSession session(sim, gains, TrajectorySettings{});
  const auto o = session.move(r, true);
  ASSERT_TRUE(o.accepted) << o.why_not;
  ASSERT_EQ(o.result.line_rms_error.size(), 4u);
  for (std::size_t j = 0; j < 4; ++j) {
    const std::uint64_t first = o.result.line_first_index[j];
    EXPECT_EQ(o.result.retrace_first_index[j] - first, 1000u);
    double sum = 0.0, worst = 0.0, lo = 1.0, hi = -1.0;
    int count = 0;
    for (const auto& s : o.samples) {
      if (s.index < first + 100 || s.index >= first + 900) continue;  // central 80 % of the 1000-sample trace
      const double e = s.reference[1] - s.position[1], slow = s.reference[0] - s.position[0];
      sum += e * e;
      worst = std::max(worst, std::abs(e));
      lo = std::min(lo, slow);
      hi = std::max(hi, slow);
      ++count;
    }
    ASSERT_EQ(count, 800);
    EXPECT_NEAR(o.result.line_rms_error[j], std::sqrt(sum / count), kSameSample);
    EXPECT_NEAR(o.result.line_max_error[j], worst, kSameSample);
    EXPECT_NEAR(o.result.line_straightness[j], hi - lo, kSameSample);
    EXPECT_LT(o.result.line_rms_error[j], 0.005 * 20e-6);  // the 0.5 % of the line
  }
}
