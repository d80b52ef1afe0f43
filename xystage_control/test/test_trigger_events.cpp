// Tier-2 tests of the trigger lines a move raises, played on the simulator in-process (SimulatedSession): RASTER
// LINE_START / FRAME_START at exactly the result's line_first_index, the pixel clock's rising edges per line,
// GOAL_ACTIVE over exactly the move's samples, IN_POSITION recomputed from the recorded samples after a step; and the
// refusals of the goal fields.
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_control/testing/simulated_session.h"
#include "xystage_control/trajectory/raster_trajectory.h"
#include "xystage_control/trajectory/trigger_events.h"

using namespace xystage_control;
using xystage_driver::Sample;
using xystage_driver::SimulatorConfig;
namespace trigger = xystage_driver::trigger;

namespace {
constexpr double kTs = 5e-5;

TrajectoryRequest raster(std::int64_t pixels) {
  TrajectoryRequest r = rasterRequest(1, 10.0, 4, {16e-6, 8.3e-6}, {3e-6, 20e-6});  // 1000-sample traces
  r.raster_pixels = pixels;
  return r;
}

std::vector<std::uint64_t> indicesWith(const std::vector<Sample>& samples, std::uint32_t line) {
  std::vector<std::uint64_t> out;
  for (const Sample& s : samples) {
    if (s.triggers & line) out.push_back(s.index);
  }
  return out;
}

/// Rising edges of `line` at indices in [first, last).
std::size_t risingEdges(const std::vector<Sample>& samples, std::uint32_t line, std::uint64_t first,
                        std::uint64_t last) {
  std::size_t n = 0;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const bool rise = (samples[k].triggers & line) && !(samples[k - 1].triggers & line);
    if (rise && samples[k].index >= first && samples[k].index < last) ++n;
  }
  return n;
}
}  // namespace

TEST(TriggerEvents, RasterLineStartsAreTheResultsLineFirstIndicesAndThePixelClockHasOneRisingEdgePerPixel) {
  SimulatorConfig sim;  // every effect on
  SimulatedSession session(sim, defaultGainSet(sim.nominal, kTs), TrajectorySettings{});
  constexpr std::int64_t kPixels = 64;
  const auto o = session.move(raster(kPixels), true, 0.01);
  ASSERT_TRUE(o.accepted) << o.why_not;
  const std::vector<std::uint64_t>& lines = o.result.line_first_index;
  ASSERT_EQ(lines.size(), 4u);
  // Then LINE_START is high in exactly the line_first_index samples, FRAME_START in the first of them only,
  EXPECT_EQ(indicesWith(o.samples, trigger::kLineStart), lines);
  EXPECT_EQ(indicesWith(o.samples, trigger::kFrameStart), std::vector<std::uint64_t>{lines[0]});
  // and the pixel clock rises kPixels times within each trace (the first at the line start), never elsewhere.
  std::size_t total = 0;
  for (std::size_t j = 0; j < lines.size(); ++j) {
    EXPECT_EQ(risingEdges(o.samples, trigger::kPixelClock, lines[j], o.result.retrace_first_index[j]),
              static_cast<std::size_t>(kPixels))
        << "line " << j;
    total += risingEdges(o.samples, trigger::kPixelClock, lines[j], lines[j] + 1);
  }
  EXPECT_EQ(total, lines.size()) << "each line's first pixel starts in its LINE_START sample";
  EXPECT_EQ(risingEdges(o.samples, trigger::kPixelClock, 0, UINT64_MAX), kPixels * lines.size());
  // GOAL_ACTIVE spans exactly the move's samples, from trajectory_first_index on.
  const std::vector<std::uint64_t> active = indicesWith(o.samples, trigger::kGoalActive);
  ASSERT_EQ(active.size(), o.move->totalSamples());
  EXPECT_EQ(active.front(), o.result.trajectory_first_index);
  EXPECT_EQ(active.back(), o.result.trajectory_first_index + o.move->totalSamples() - 1);
  EXPECT_GT(o.samples.back().index, active.back()) << "the tail after the move is recorded, and not active";
}

TEST(TriggerEvents, InPositionRisesAfterAStepSettlesAndIsTheRecordedErrorWithinTheToleranceForTheDwell) {
  SimulatorConfig sim;
  SimulatedSession session(sim, defaultGainSet(sim.nominal, kTs), TrajectorySettings{});
  session.run(0.5);
  const Sample start = session.loop().latestSample();
  TrajectoryRequest step;
  step.type = static_cast<int>(Shape::kStep);
  step.axes = kAxisMaskX;
  step.mode = static_cast<int>(ControllerMode::kFeedback);
  step.target = {start.position[0] + 2e-6, start.position[1]};
  step.duration = 0.2;
  constexpr double kTolerance = 5e-9;   // m
  constexpr std::uint32_t kDwell = 40;  // samples
  step.in_position_tolerance = kTolerance;
  step.in_position_dwell = kDwell * kTs;
  const auto o = session.move(step, true);
  ASSERT_TRUE(o.accepted) << o.why_not;
  ASSERT_EQ(o.move->in_position_dwell_samples, kDwell);
  // Independent recomputation from the recorded samples: in position once, for 40 samples in a row, the reference
  // did not change since the previous sample and both axes were within 5 nm (compared from the first sample that
  // breaks the condition on: the step itself at the latest).
  const std::uint64_t first = o.result.trajectory_first_index;
  std::size_t mismatches = 0, high = 0;
  std::uint32_t run = 0;
  bool synced = false;
  std::uint64_t step_index = 0, rise = 0;
  for (std::size_t k = 1; k < o.samples.size(); ++k) {
    const Sample& s = o.samples[k];
    const Sample& p = o.samples[k - 1];
    if (s.index < first) continue;
    bool within = true;
    for (int a = 0; a < 2; ++a) {
      within = within && s.reference[a] == p.reference[a] && std::abs(s.reference[a] - s.position[a]) <= kTolerance;
    }
    run = within ? run + 1 : 0;
    synced = synced || !within;  // the law's count before the first recorded sample is unknown until it resets
    const bool in = (s.triggers & trigger::kInPosition) != 0;
    if (synced) mismatches += (run >= kDwell) != in ? 1 : 0;
    high += in ? 1 : 0;
    if (step_index == 0 && s.reference[0] - p.reference[0] > 1e-6) step_index = s.index;
    if (step_index != 0 && rise == 0 && in) rise = s.index;
  }
  EXPECT_EQ(mismatches, 0u);
  ASSERT_GT(step_index, 0u) << "the step was played";
  ASSERT_GT(rise, step_index) << "IN_POSITION rose after the step";
  // It rises once the step has settled: not before the 2 % (40 nm) settling time, and within the hold.
  EXPECT_GE((rise - step_index) * kTs, o.result.step[0].settling_time);
  EXPECT_LT((rise - step_index) * kTs, 0.2);
  EXPECT_GT(high, 100u);
}

TEST(TriggerEvents, GoalFieldsAreValidatedWithRefusalsNamingThem) {
  SimulatorConfig sim;
  const TrajectoryBuilder b(TrajectorySettings{},
                            {InverseModel(sim.nominal[0], kTs), InverseModel(sim.nominal[1], kTs)});
  const AxisArray from{16e-6, 8.3e-6};
  std::string why;
  // 1000-sample traces: 500 pixels of 2 samples fit, 501 do not.
  const auto fits = b.build(raster(500), from, &why);
  ASSERT_TRUE(fits) << why;
  EXPECT_EQ(fits->events.size(), fits->properSamples());
  EXPECT_FALSE(b.build(raster(501), from, &why));
  EXPECT_NE(why.find("raster_pixels 501"), std::string::npos) << why;
  EXPECT_NE(why.find("at most 500 pixels"), std::string::npos) << why;
  EXPECT_FALSE(b.build(raster(-1), from, &why));
  EXPECT_NE(why.find("raster_pixels"), std::string::npos) << why;

  TrajectoryRequest step;
  step.type = static_cast<int>(Shape::kStep);
  step.axes = kAxisMaskX;
  step.target = {17e-6, 8.3e-6};
  step.raster_pixels = 10;
  EXPECT_FALSE(b.build(step, from, &why));
  EXPECT_NE(why.find("raster_pixels is for RASTER goals only"), std::string::npos) << why;
  step.raster_pixels = 0;
  for (double bad : {-1e-9, std::nan("")}) {
    step.in_position_tolerance = bad;
    EXPECT_FALSE(b.build(step, from, &why));
    EXPECT_NE(why.find("in_position_tolerance"), std::string::npos) << why;
  }
  step.in_position_tolerance = 0.0;
  for (double bad : {-1e-3, 11.0, std::nan("")}) {
    step.in_position_dwell = bad;
    EXPECT_FALSE(b.build(step, from, &why));
    EXPECT_NE(why.find("in_position_dwell"), std::string::npos) << why;
  }
  step.in_position_dwell = 0.0;
  const auto plain = b.build(step, from, &why);
  ASSERT_TRUE(plain) << why;
  EXPECT_NEAR(plain->in_position_tolerance, kDefaultInPositionTolerance, 1e-15);
  EXPECT_EQ(plain->in_position_dwell_samples, 20u) << "1 ms at 50 us";
  EXPECT_TRUE(plain->events.empty()) << "only a RASTER carries prepared events";
}
