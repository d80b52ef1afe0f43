// Tier-1 tests of the PATH and RASTER shapes (path_trajectory.h): the spline, the sample-exact path, and every
// refusal naming its field and sample index; the raster's geometry and its feasibility named in line-rate terms.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "test_config.h"
#include "xystage_control/trajectory/path_trajectory.h"
#include "xystage_control/trajectory/raster_trajectory.h"

using namespace xystage_control;
using namespace xystage_control::testing;

namespace {
constexpr double kSplineExact = 1e-15;  // m-scale values: a cubic is reproduced to rounding
const AxisArray kFrom{18e-6, 18e-6};

TrajectoryRequest pathRequest(std::vector<double> t, std::vector<double> x, std::vector<double> y) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kPath);
  r.axes = kAxisMaskX | kAxisMaskY;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  r.path_time = std::move(t);
  r.path_x = std::move(x);
  r.path_y = std::move(y);
  return r;
}

TrajectoryRequest rasterRequest(int fast, double rate, double size, std::int64_t lines) {
  return xystage_control::rasterRequest(fast, rate, lines, {8e-6, 8e-6}, {size, size});
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}
}  // namespace

TEST(ClampedCubicSpline, InterpolatesTheKnotsAndStartsAndEndsAtRest) {
  const ClampedCubicSpline s({0.0, 0.1, 0.25, 0.4}, {1.0, 3.0, 2.0, 5.0});
  EXPECT_NEAR(s(0.1), 3.0, kSplineExact);
  EXPECT_NEAR(s(0.25), 2.0, kSplineExact);
  const double h = 1e-8;
  EXPECT_NEAR((s(h) - s(0.0)) / h, 0.0, 1e-4);  // zero end slope (the knots' slopes are ~20 per s)
  EXPECT_NEAR((s(0.4) - s(0.4 - h)) / h, 0.0, 1e-4);
  // Continuous slope and curvature at an interior knot.
  const double d = 1e-5;
  const double left = (s(0.1) - s(0.1 - d)) / d, right = (s(0.1 + d) - s(0.1)) / d;
  EXPECT_NEAR(left, right, 1e-2);
}

TEST(PathTrajectory, TwentyKilohertzSamplesArePlayedSampleExactBetweenPreviewAndPostView) {
  const auto b = builder();
  std::vector<double> x(2000), y(2000, 18e-6);
  for (std::size_t k = 0; k < x.size(); ++k) x[k] = 18e-6 + 2.5e-6 * std::sin(2 * M_PI * 10.0 * k * kTs);
  TrajectoryRequest r = pathRequest({}, x, {});
  r.axes = kAxisMaskX;
  std::string why;
  const auto t = b.build(r, kFrom, &why);
  ASSERT_TRUE(t) << why;
  const std::size_t pre = 200, post = 200;  // 10 ms each at 20 kHz
  ASSERT_EQ(t->properSamples(), pre + x.size() + post);
  EXPECT_EQ(t->reference[0][pre + 123], x[123]);
  EXPECT_EQ(t->reference[0][0], x[0]);
  EXPECT_EQ(t->settling_samples, pre);
  EXPECT_EQ(t->trailing_samples, post);
  EXPECT_TRUE(t->reference[1].empty());
  // The feedforward starts and ends at the static input of the rest points.
  EXPECT_NEAR(t->feedforward[0].front(), x.front() / b.inverse(0).dcGain(), 1e-3);
  EXPECT_NEAR(t->feedforward[0].back(), x.back() / b.inverse(0).dcGain(), 1e-3);
}

TEST(PathTrajectory, TimedSamplesAreInterpolatedOnTheGrid) {
  const auto b = builder();
  std::string why;
  const auto t = b.build(pathRequest({0.0, 0.1, 0.2}, {10e-6, 12e-6, 11e-6}, {10e-6, 10e-6, 14e-6}), kFrom, &why);
  ASSERT_TRUE(t) << why;
  EXPECT_EQ(t->properSamples(), 200u + 4001u + 200u);
  EXPECT_NEAR(t->reference[0][200 + 2000], 12e-6, kSplineExact);
  EXPECT_NEAR(t->reference[1][200 + 4000], 14e-6, kSplineExact);
}

TEST(PathTrajectory, RefusesNonMonotonicTimeNamingFieldAndIndex) {
  std::string why;
  EXPECT_FALSE(builder().build(pathRequest({0.0, 0.1, 0.1, 0.3}, {1e-5, 1e-5, 1e-5, 1e-5}, {1e-5, 1e-5, 1e-5, 1e-5}),
                               kFrom, &why));
  EXPECT_TRUE(has(why, "path_time[2]")) << why;
  EXPECT_TRUE(has(why, "sample 2")) << why;
  EXPECT_TRUE(has(why, "strictly increase")) << why;
}

TEST(PathTrajectory, RefusesNaNNamingFieldAndIndex) {
  std::string why;
  EXPECT_FALSE(builder().build(pathRequest({0.0, 0.1, 0.2}, {1e-5, 1e-5, 1e-5}, {1e-5, NAN, 1e-5}), kFrom, &why));
  EXPECT_TRUE(has(why, "path_y[1] (sample 1) is not a finite number")) << why;
  EXPECT_FALSE(builder().build(pathRequest({0.0, INFINITY, 0.2}, {1e-5, 1e-5, 1e-5}, {1e-5, 1e-5, 1e-5}), kFrom, &why));
  EXPECT_TRUE(has(why, "path_time[1] (sample 1) is not a finite number")) << why;
}

TEST(PathTrajectory, RefusesOutOfTravelNamingFieldAndIndex) {
  std::vector<double> x(1000, 20e-6);
  x[777] = 41.5e-6;
  TrajectoryRequest r = pathRequest({}, x, {});
  r.axes = kAxisMaskX;
  std::string why;
  EXPECT_FALSE(builder().build(r, kFrom, &why));
  EXPECT_TRUE(has(why, "path_x")) << why;
  EXPECT_TRUE(has(why, "sample 777")) << why;
  EXPECT_TRUE(has(why, "travel")) << why;
}

TEST(PathTrajectory, RefusesAPathTooFastForTheAmplifierNamingTheWorstSampleAndTheSlowdown) {
  // A 20 um rise in 20 ms on X: through Gxx's 2 Hz pole ~1 mm/s needs ~20 V above the static input.
  std::vector<double> x(4000, 25e-6);
  for (std::size_t k = 0; k < 400; ++k) {
    const double u = k / 400.0;
    x[k] = 5e-6 + 20e-6 * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
  }
  TrajectoryRequest r = pathRequest({}, x, {});
  r.axes = kAxisMaskX;
  std::string why;
  EXPECT_FALSE(builder().build(r, kFrom, &why)) << why;
  EXPECT_TRUE(has(why, "path_x: the inverse of the nominal model says x needs")) << why;
  const std::size_t at = std::stoul(why.substr(why.find("near sample ") + 12));
  EXPECT_LT(at, 400u) << why;  // during the rise
  EXPECT_TRUE(has(why, "x slower")) << why;
}

TEST(PathTrajectory, RefusesAboveTheLengthCapNamingTheFirstSampleBeyondAndTheMemory) {
  TrajectorySettings s;
  s.max_duration = 0.5;  // 10000 samples
  const auto b = builder(s);
  TrajectoryRequest r = pathRequest({}, std::vector<double>(10001, 1e-5), {});
  r.axes = kAxisMaskX;
  std::string why;
  EXPECT_FALSE(b.build(r, kFrom, &why));
  EXPECT_TRUE(has(why, "sample 10000 is the first beyond the cap of 10000 samples")) << why;
  EXPECT_TRUE(has(why, "MB")) << why;
  r = pathRequest({0.0, 0.3, 0.6}, {1e-5, 1e-5, 1e-5}, {});
  r.axes = kAxisMaskX;
  EXPECT_FALSE(b.build(r, kFrom, &why));
  EXPECT_TRUE(has(why, "path_time[2]")) << why;
  EXPECT_TRUE(has(why, "sample 2")) << why;
}

TEST(PathTrajectory, RefusesSpeedAndAccelerationAboveTheConfiguredLimits) {
  TrajectorySettings s;
  s.path_max_speed = 1e-4;
  std::vector<double> x(400, 10e-6);
  for (std::size_t k = 100; k < 400; ++k) x[k] = 10e-6 + (k - 100) * 2e-4 * kTs;  // 200 um/s from sample 100
  TrajectoryRequest r = pathRequest({}, x, {});
  r.axes = kAxisMaskX;
  std::string why;
  EXPECT_FALSE(builder(s).build(r, kFrom, &why));
  EXPECT_TRUE(has(why, "path_x: x moves at 0.2 mm/s at sample 100")) << why;
  s = TrajectorySettings{};
  s.path_max_acceleration = 1.0;
  EXPECT_FALSE(builder(s).build(r, kFrom, &why));
  EXPECT_TRUE(has(why, "accelerates")) << why;
  EXPECT_TRUE(has(why, "sample 100")) << why;
}

TEST(PathTrajectory, RefusesAnArrayForAHeldAxisAndMismatchedLengths) {
  TrajectoryRequest r = pathRequest({}, {1e-5, 1e-5}, {1e-5, 1e-5});
  r.axes = kAxisMaskX;
  std::string why;
  EXPECT_FALSE(builder().build(r, kFrom, &why));
  EXPECT_TRUE(has(why, "path_y is given but axes")) << why;
  r = pathRequest({}, {1e-5, 1e-5}, {1e-5});
  EXPECT_FALSE(builder().build(r, kFrom, &why));
  EXPECT_TRUE(has(why, "path_y has 1 samples")) << why;
}

TEST(RasterTrajectory, TracesSpanTheRectangleAndLinesStartWhereStated) {
  const auto b = builder();
  TrajectoryRequest r = rasterRequest(1, 10.0, 20e-6, 21);  // 1 um slow steps
  std::string why;
  const auto t = b.build(r, kFrom, &why);
  ASSERT_TRUE(t) << why;
  ASSERT_EQ(t->trace_starts.size(), 21u);
  EXPECT_EQ(t->trace_samples, 1000u);
  EXPECT_EQ(t->trace_starts[1], 200u + 2000u);
  EXPECT_EQ(t->retrace_starts[1], 200u + 3000u);
  const auto& fast = t->reference[1];
  const auto [lo, hi] = std::minmax_element(fast.begin(), fast.end());
  EXPECT_NEAR(*lo, 8e-6, 1e-12);
  EXPECT_NEAR(*hi, 28e-6, 1e-12);
  EXPECT_NEAR(fast[t->retrace_starts[2]], 28e-6, 1e-12);  // the top tip
  // Slow axis: the staircase level of line j is origin + j size / (lines - 1), flat over the trace.
  EXPECT_NEAR(t->reference[0][t->trace_starts[2] + 500], 8e-6 + 2.0 * 20e-6 / 20.0, 1e-15);
  EXPECT_NEAR(t->reference[0][t->trace_starts[20] + 100], 28e-6, 1e-15);
  // The central 80 % of a trace is linear: constant step per sample.
  const std::size_t a = t->trace_starts[1] + 100, z = t->trace_starts[1] + 900;
  const double step = fast[a + 1] - fast[a];
  EXPECT_NEAR(fast[z] - fast[a], step * (z - a), 1e-15);
}

TEST(RasterTrajectory, TwentyMicronTenHertzOnXIsRefusedWithTheFastestLineRateAndYIsAccepted) {
  // The README's feasibility example: X is an integrator above 2 Hz (~47 um/(V s)), so a 20 um, 10 Hz line needs
  // about +-8.5 V about the static input: refused; on Y (no integrator) about +-3.5 V: accepted.
  const auto b = builder();
  std::string why;
  EXPECT_FALSE(b.build(rasterRequest(0, 10.0, 20e-6, 21), kFrom, &why));
  EXPECT_TRUE(has(why, "on x the fastest line rate for a 20 um line from 8 um (")) << why;
  EXPECT_TRUE(has(why, "the longest line at 10 Hz from there is")) << why;
  // The fastest rate it names is accepted, 5 % above it is not.
  const double rate = std::stod(why.substr(why.find(" V at rest) is ") + 15));
  EXPECT_GT(rate, 2.0);
  EXPECT_LT(rate, 10.0);
  EXPECT_TRUE(b.build(rasterRequest(0, rate, 20e-6, 21), kFrom, &why)) << why;
  EXPECT_FALSE(b.build(rasterRequest(0, 1.05 * rate, 20e-6, 21), kFrom, &why));
  EXPECT_TRUE(b.build(rasterRequest(1, 10.0, 20e-6, 21), kFrom, &why)) << why;
}

namespace {
/// The number after `marker` in `text` (NaN when the marker is missing).
double numberAfter(const std::string& text, const std::string& marker) {
  const std::size_t at = text.find(marker);
  return at == std::string::npos ? NAN : std::stod(text.substr(at + marker.size()));
}

TrajectoryRequest rasterFrom(int fast, double rate, double size, std::int64_t lines, double origin_fast,
                             double origin_slow) {
  TrajectoryRequest r = rasterRequest(fast, rate, size, lines);
  r.raster_origin[fast] = origin_fast;
  r.raster_origin[1 - fast] = origin_slow;
  return r;
}
}  // namespace

TEST(RasterTrajectory, TheSlowdownARefusalNamesIsAccepted) {
  // Given rasters too fast for the amplifier on their fast axis (X: an integrator above 2 Hz; Y at 50 Hz)
  const std::vector<TrajectoryRequest> too_fast = {
      rasterFrom(0, 10.0, 20e-6, 4, 8.5e-6, 8.3e-6),    rasterFrom(0, 10.0, 20e-6, 21, 8e-6, 8e-6),
      rasterFrom(0, 10.0, 10e-6, 10, 13.5e-6, 13.5e-6), rasterFrom(0, 7.0, 20e-6, 4, 10e-6, 8.3e-6),
      rasterFrom(1, 50.0, 20e-6, 41, 8.3e-6, 8.3e-6),   rasterFrom(1, 40.0, 20e-6, 61, 8.3e-6, 10e-6)};
  const auto b = builder();
  int slow_axis_refusals = 0;
  for (const TrajectoryRequest& r : too_fast) {
    std::string why;
    ASSERT_FALSE(b.build(r, kFrom, &why)) << r.raster_line_rate;
    // When the line rate is divided by the factor the refusal names, and set to the fastest rate it names,
    const double factor = numberAfter(why, "it fits run ");
    ASSERT_TRUE(std::isfinite(factor)) << why;
    EXPECT_GT(factor, 1.0) << why;
    EXPECT_TRUE(has(why, "(raster_line_rate / ")) << why;
    TrajectoryRequest slower = r;
    slower.raster_line_rate = r.raster_line_rate / factor;
    std::string again;
    // Then both are accepted.
    EXPECT_TRUE(b.build(slower, kFrom, &again)) << why << "\n -> " << again;
    if (!has(why, "the fastest line rate for")) {
      ++slow_axis_refusals;  // refused on the slow axis's step, which names no line rate
      continue;
    }
    slower.raster_line_rate = numberAfter(why, " V at rest) is ");
    EXPECT_TRUE(b.build(slower, kFrom, &again)) << why << "\n -> " << again;
  }
  EXPECT_LE(slow_axis_refusals, 1);
}

TEST(PathTrajectory, TheSlowdownARefusalNamesIsAcceptedWithTheTimesScaled) {
  // Given a 20 um rise in 20 ms on X (sample-exact) and the same path as timed knots, both too fast
  std::vector<double> x(4000, 25e-6), time(4000);
  for (std::size_t k = 0; k < 4000; ++k) {
    const double u = std::min(k / 400.0, 1.0);
    x[k] = 5e-6 + 20e-6 * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    time[k] = k * kTs;
  }
  for (bool timed : {false, true}) {
    TrajectoryRequest r = pathRequest(timed ? time : std::vector<double>{}, x, {});
    r.axes = kAxisMaskX;
    std::string why;
    ASSERT_FALSE(builder().build(r, kFrom, &why));
    const double factor = numberAfter(why, "it fits run ");
    ASSERT_TRUE(std::isfinite(factor)) << why;
    EXPECT_TRUE(has(why, timed ? "(path_time x " : "(path_time[i] = i x Ts x ")) << why;
    // When the times are scaled by the factor named, Then the path is accepted.
    for (std::size_t k = 0; k < time.size(); ++k) time[k] = k * kTs * factor;
    r.path_time = time;
    std::string again;
    EXPECT_TRUE(builder().build(r, kFrom, &again)) << why << "\n -> " << again;
    for (std::size_t k = 0; k < time.size(); ++k) time[k] = k * kTs;
  }
}

TEST(RasterTrajectory, ABoundJustOutsideTheRangeDoesNotPrintAsInside) {
  // Given a raster refused by a hair (its slow X axis a little above 10 V): Y fast at 50 Hz, the line rate bisected
  // to within 1e-5 of the fastest accepted one
  const auto b = builder();
  TrajectoryRequest r = rasterFrom(1, 50.0, 20e-6, 4, 8.3e-6, 8.3e-6);
  double ok = 0.5, bad = r.raster_line_rate;
  std::string why;
  for (int i = 0; i < 40 && bad - ok > 1e-5 * bad; ++i) {
    r.raster_line_rate = 0.5 * (ok + bad);
    (b.build(r, kFrom, &why) ? ok : bad) = r.raster_line_rate;
  }
  r.raster_line_rate = bad;
  ASSERT_FALSE(b.build(r, kFrom, &why));
  // Then the bounds it prints lie outside 0 .. 10 V as the true ones do, and so does the worst sample's value.
  const double lo = numberAfter(why, " needs "), hi = numberAfter(why, " V .. ");
  ASSERT_TRUE(std::isfinite(lo) && std::isfinite(hi)) << why;
  EXPECT_TRUE(lo < 0.0 || hi > 10.0) << why;
  const double worst = numberAfter(why, "(worst ");
  EXPECT_TRUE(worst < 0.0 || worst > 10.0) << why;
}

TEST(RasterTrajectory, AnOriginOnTheRailIsNamedWithTheOriginsThatFit) {
  // Given the Y line from 0 um: its input at rest is 0 V, on the rail, and the nonminimum-phase inverse dips below
  const auto b = builder();
  TrajectoryRequest r = rasterFrom(1, 10.0, 20e-6, 4, 0.0, 16e-6);
  r.raster_size = {5e-6, 20e-6};
  std::string why;
  ASSERT_FALSE(b.build(r, kFrom, &why));
  // Then no slowdown is offered, the rest voltage is named, and no negative or zero length or rate is printed
  EXPECT_TRUE(has(why, "no slower run within max_duration fits")) << why;
  EXPECT_TRUE(has(why, "on y no line rate fits a 20 um line from 0 um (0 V at rest)")) << why;
  EXPECT_FALSE(has(why, "-0 um")) << why;
  EXPECT_FALSE(has(why, " is 0 Hz")) << why;
  // And an origin from the range it names is accepted at the same rate.
  const std::string origins = "fits from an origin on y in ";
  ASSERT_TRUE(has(why, origins)) << why;
  const std::string range = why.substr(why.find(origins) + origins.size());
  const double from = std::stod(range), upper = numberAfter(range, " .. ");
  EXPECT_LT(from, upper) << why;
  r.raster_origin[1] = 0.5 * (from + upper) * 1e-6;
  std::string again;
  EXPECT_TRUE(b.build(r, kFrom, &again)) << why << "\n -> " << again;
}

TEST(PathTrajectory, ATravelRefusalNamesTheFurthestExcursionAndItsSample) {
  // Given a path on X that leaves the 41 um travel by 0.05 um at sample 500 and reaches 44 um at sample 700
  std::vector<double> x(1000, 20e-6);
  for (std::size_t k = 500; k < 800; ++k) x[k] = 41.05e-6;
  x[700] = 44e-6;
  TrajectoryRequest r = pathRequest({}, x, {});
  r.axes = kAxisMaskX;
  std::string why;
  ASSERT_FALSE(builder().build(r, kFrom, &why));
  // Then the refusal names the worst value and its sample, and says from where the path is outside.
  EXPECT_TRUE(
      has(why, "path_x: x reaches 44 um at sample 700 (t = 0.035 s), its furthest outside the travel 0 .. 41 um"))
      << why;
  EXPECT_TRUE(has(why, "(outside from sample 500")) << why;
  // And a timed path names the user's sample: y leaves at 41.05 um between samples 59 and 60, peaks at sample 60.
  std::vector<double> t(80), y(80, 20e-6);
  for (std::size_t i = 0; i < 80; ++i) t[i] = 0.01 * i;
  y[59] = 38e-6;
  y[60] = 44e-6;
  r = pathRequest(t, {}, y);
  r.axes = kAxisMaskY;
  ASSERT_FALSE(builder().build(r, kFrom, &why));
  EXPECT_TRUE(has(why, "path_y: y reaches")) << why;
  EXPECT_TRUE(has(why, "its furthest outside the travel")) << why;
  EXPECT_TRUE(has(why, "between samples 59 and 60)")) << why;
  const double worst = numberAfter(why, "y reaches ");
  EXPECT_GE(worst, 44.0) << why;
}
