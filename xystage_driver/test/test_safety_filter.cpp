// Tier-1 tests of the safety rules on their own, sample by sample, with the numbers at their edges.
#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "xystage_driver/safety_filter.h"

using namespace xystage_driver;

namespace {
constexpr double kTs = 5e-5;        // s
constexpr double kVoltTol = 1e-12;  // V
constexpr double kNanoVolt = 1e-9;  // V

DeviceReading at(double x, double y, std::uint32_t status = 0) {
  DeviceReading r;
  r.position = {x, y};
  r.status = status;
  return r;
}
}  // namespace

TEST(SafetyFilter, ASlewStepOfExactlySlewRateTimesTsPassesAndOneNanovoltMoreIsLimited) {
  SafetyConfig config;
  config.slew_rate = 2.0e4;                    // V/s
  const double step = config.slew_rate * kTs;  // 1 V per sample
  SafetyFilter filter(config, kTs, {0.0, 0.0});
  AxisArray u{step, 0.0};
  EXPECT_EQ(filter.limitOutput(u) & fault::kSlewLimited, 0u);
  EXPECT_NEAR(u[0], step, kVoltTol);
  AxisArray v{u[0] + step + kNanoVolt, 0.0};
  EXPECT_NE(filter.limitOutput(v) & fault::kSlewLimited, 0u);
  EXPECT_NEAR(v[0], 2.0 * step, kVoltTol) << "limited to exactly one step from the last command";
  EXPECT_NEAR(filter.lastCommand()[0], 2.0 * step, kVoltTol);
  EXPECT_EQ(filter.counters().slew_limited, 1u);
  AxisArray down{0.0, 0.0};
  filter.limitOutput(down);
  EXPECT_NEAR(down[0], step, kVoltTol) << "downwards as well";
}

TEST(SafetyFilter, CommandsAreClampedToTheVoltageRangeAndCounted) {
  SafetyConfig config;
  config.slew_rate = 0.0;  // no limit
  SafetyFilter filter(config, kTs, {5.0, 5.0});
  AxisArray u{10.5, -0.25};
  const std::uint32_t flags = filter.limitOutput(u);
  EXPECT_NE(flags & fault::kSaturatedX, 0u);
  EXPECT_NE(flags & fault::kSaturatedY, 0u);
  EXPECT_NEAR(u[0], 10.0, kVoltTol);
  EXPECT_NEAR(u[1], 0.0, kVoltTol);
  AxisArray inside{10.0, 0.0};
  EXPECT_EQ(filter.limitOutput(inside), 0u) << "the range limits themselves pass";
  EXPECT_EQ(filter.counters().saturated[kAxisX], 1u);
  EXPECT_EQ(filter.counters().saturated[kAxisY], 1u);
}

TEST(SafetyFilter, ANonFiniteCommandIsReplacedByTheLastOne) {
  SafetyFilter filter(SafetyConfig{}, kTs, {2.5, 3.5});
  AxisArray u{NAN, INFINITY};
  EXPECT_NE(filter.limitOutput(u) & fault::kCommandNan, 0u);
  EXPECT_NEAR(u[0], 2.5, kVoltTol);
  EXPECT_NEAR(u[1], 3.5, kVoltTol);
}

TEST(SafetyFilter, SensorNanAndReadingsOutsideTheRangeAreFaultsAndTheLimitsThemselvesAreNot) {
  SafetyConfig config;  // position range [-2, 43] um
  SafetyFilter filter(config, kTs, {0.0, 0.0});
  EXPECT_EQ(filter.checkInput(at(43e-6, -2e-6)), 0u);
  EXPECT_EQ(filter.checkInput(at(43.001e-6, 1e-6)), fault::kSensorRange);
  EXPECT_EQ(filter.checkInput(at(1e-6, -2.001e-6)), fault::kSensorRange);
  EXPECT_EQ(filter.checkInput(at(NAN, 1e-6)), fault::kSensorNan);
  // Fault bits the device reports are live conditions; status bits are not.
  EXPECT_EQ(filter.checkInput(at(2e-6, 2e-6, fault::kControllerStalled | fault::kSaturatedX)),
            fault::kControllerStalled);
}

TEST(SafetyFilter, StuckAfterExactlyStuckSamplesIdenticalReadingsWhileTheCommandMoved) {
  SafetyConfig config;
  config.stuck_samples = 400;
  config.stuck_command_change = 0.2;  // V
  SafetyFilter filter(config, kTs, {1.0, 1.0});
  const DeviceReading frozen = at(5e-6, 5e-6);
  // Given the first reading and then identical ones, while the command on X ramps by 0.01 V per sample
  // (3.99 V after 399 repeats, far beyond 0.2 V): the 400th repeat is the first that is a stuck sensor.
  EXPECT_EQ(filter.checkInput(frozen), 0u);
  AxisArray u{1.0, 1.0};
  filter.limitOutput(u);
  for (int k = 1; k <= 400; ++k) {
    const std::uint32_t flags = filter.checkInput(frozen);
    if (k < 400) {
      ASSERT_EQ(flags & fault::kSensorStuck, 0u) << "repeat " << k;
    } else {
      EXPECT_EQ(flags, fault::kSensorStuck) << "repeat " << k;
    }
    u = {1.0 + 0.01 * k, 1.0};
    filter.limitOutput(u);
  }
}

TEST(SafetyFilter, AConstantReadingIsNotStuckWhileTheCommandMovesByNoMoreThanTheThreshold) {
  SafetyConfig config;
  config.stuck_samples = 400;
  config.stuck_command_change = 0.2;
  SafetyFilter filter(config, kTs, {1.0, 1.0});
  const DeviceReading frozen = at(5e-6, 5e-6);
  std::uint32_t seen = 0;
  for (int k = 0; k < 2000; ++k) {
    seen |= filter.checkInput(frozen);
    AxisArray u{1.0 + 0.1 * std::sin(0.01 * k), 1.0};  // within +-0.1 V of where it was
    filter.limitOutput(u);
  }
  EXPECT_EQ(seen & fault::kSensorStuck, 0u);
}

TEST(SafetyFilter, TheLatchRefusesAResetWhileTheConditionPersistsAndClearsOnSuccess) {
  SafetyFilter filter(SafetyConfig{}, kTs, {0.0, 0.0});
  EXPECT_TRUE(filter.reset(0).ok) << "nothing latched: a reset is a no-op success";
  EXPECT_EQ(filter.reset(0).flags, 0u);
  EXPECT_TRUE(filter.latch(fault::kSensorNan));
  EXPECT_FALSE(filter.latch(fault::kDeviceError)) << "already safe: latched as well, not entered again";
  EXPECT_TRUE(filter.safe());
  EXPECT_EQ(filter.flags(0), fault::kSensorNan | fault::kDeviceError | fault::kSafeState);
  const SafetyFilter::ResetResult refused = filter.reset(fault::kSensorNan | fault::kSaturatedX);
  EXPECT_FALSE(refused.ok);
  EXPECT_EQ(refused.flags, fault::kSensorNan) << "the persisting fault, without the status bits";
  EXPECT_TRUE(filter.safe());
  EXPECT_NE(SafetyFilter::explainRefusal(refused.flags).find("NaN"), std::string::npos);
  const SafetyFilter::ResetResult ok = filter.reset(fault::kSaturatedX);
  EXPECT_TRUE(ok.ok);
  EXPECT_EQ(ok.flags, fault::kSensorNan | fault::kDeviceError) << "reports what was latched";
  EXPECT_FALSE(filter.safe());
  EXPECT_EQ(filter.latched(), 0u);
  EXPECT_EQ(filter.counters().faults, 1u);
}

TEST(SafetyFilter, DescribesFaultFlagsByName) {
  EXPECT_EQ(describeFaultFlags(0), "NONE");
  EXPECT_EQ(describeFaultFlags(fault::kSensorNan | fault::kSafeState), "SENSOR_NAN|SAFE_STATE");
  EXPECT_EQ(describeFaultFlags(fault::kOscillation), "OSCILLATION");
}

namespace {
// Feeds `u(k)` for X (Y held at 5 V) through limitOutput and checkOscillation; returns the first sample index that
// raised kOscillation, or -1.
template <typename Command>
long firstOscillation(SafetyFilter& filter, long samples, Command u) {
  for (long k = 0; k < samples; ++k) {
    AxisArray c{u(k), 5.0};
    filter.limitOutput(c);
    if (filter.checkOscillation(c, static_cast<std::uint64_t>(k)) & fault::kOscillation) return k;
  }
  return -1;
}

SafetyConfig chatterConfig(double slew_rate) {
  SafetyConfig config;  // the defaults: 5 V swing, 10 reversals, 50 ms
  config.slew_rate = slew_rate;
  return config;
}
}  // namespace

TEST(SafetyFilter, AZeroToTenVoltSquareAtOneKilohertzTripsOnItsTenthReversalAfterFivePointFiveMs) {
  // Given 0 V for 10 samples, 10 V for 10 samples, ... (1 kHz at 20 kHz, no slew limit): the rise at sample 10 is
  // the first move (not a reversal); each later edge, every 10 samples, is one. The 10th reversal is the edge at
  // sample 110 (5.5 ms of loop time), and nothing trips before it.
  const SafetyConfig config = chatterConfig(0.0);
  ASSERT_EQ(config.oscillation_reversals, 10u);
  SafetyFilter filter(config, kTs, {0.0, 5.0});
  const long trip = firstOscillation(filter, 2000, [](long k) { return (k / 10) % 2 ? 10.0 : 0.0; });
  EXPECT_EQ(trip, 10 + 10 * 10);
  EXPECT_NEAR(trip * kTs, 5.5e-3, 1e-12);
  EXPECT_EQ(filter.counters().reversals_peak, 10u);
}

TEST(SafetyFilter, TheSameSquareThroughTheSlewLimitTripsFiveSamplesLaterPerReversal) {
  // At 1 V per sample each edge becomes a 10-sample ramp; a reversal is confirmed once the ramp has come back by
  // the 5 V swing (5 samples after the edge), so the 10th reversal is at sample 110 + 4 = 114.
  SafetyFilter filter(chatterConfig(2.0e4), kTs, {0.0, 5.0});
  EXPECT_EQ(firstOscillation(filter, 2000, [](long k) { return (k / 10) % 2 ? 10.0 : 0.0; }), 114);
}

TEST(SafetyFilter, ChatterSlowerThanTenReversalsPerWindowNeverTrips) {
  // A 0-10 V square with 6 ms half-periods: 10 reversals span 9 x 6 ms = 54 ms > the 50 ms window. 5 ms
  // half-periods (45 ms) trip.
  SafetyFilter slow(chatterConfig(0.0), kTs, {0.0, 5.0});
  EXPECT_EQ(firstOscillation(slow, 40000, [](long k) { return (k / 120) % 2 ? 10.0 : 0.0; }), -1);
  EXPECT_EQ(slow.counters().reversals_peak, 9u);
  SafetyFilter fast(chatterConfig(0.0), kTs, {0.0, 5.0});
  EXPECT_EQ(firstOscillation(fast, 40000, [](long k) { return (k / 100) % 2 ? 10.0 : 0.0; }), 100 + 10 * 100);
}

TEST(SafetyFilter, ATenHertzFullRangeSineNeverTrips) {
  // 0-10 V at 10 Hz for 10 s: 20 reversals a second, 1 per 50 ms window at most.
  SafetyFilter filter(chatterConfig(2.0e4), kTs, {5.0, 5.0});
  const double w = 2.0 * M_PI * 10.0 * kTs;
  EXPECT_EQ(firstOscillation(filter, 200000, [&](long k) { return 5.0 + 5.0 * std::sin(w * k); }), -1);
  EXPECT_LE(filter.counters().reversals_peak, 2u);
  EXPECT_GE(filter.counters().reversals_peak, 1u) << "its reversals are counted: the sine does swing 10 V";
}

TEST(SafetyFilter, ASlewLimitedRampAndNoiseAtHoldNeverTrip) {
  // A 0 -> 10 V request (slewed over 10 samples) held, then back, every 100 ms; and +-2 V of noise on top of
  // 5 V at every sample (below the 5 V swing, however fast).
  SafetyFilter ramp(chatterConfig(2.0e4), kTs, {0.0, 5.0});
  EXPECT_EQ(firstOscillation(ramp, 100000, [](long k) { return (k / 2000) % 2 ? 10.0 : 0.0; }), -1);
  SafetyFilter noise(chatterConfig(0.0), kTs, {5.0, 5.0});
  EXPECT_EQ(firstOscillation(noise, 100000, [](long k) { return k % 2 ? 7.0 : 3.0; }), -1);
  EXPECT_EQ(noise.counters().reversals_peak, 0u);
}

TEST(SafetyFilter, OscillationIsLatchedOnlySoAResetIsAcceptedAndCountsReversalsAfresh) {
  // The chatter stops once the output holds, so OSCILLATION is not a live condition: a reset succeeds, reports it,
  // and the history is cleared: the next trip takes the full 10 reversals again (the first move not counted).
  SafetyFilter filter(chatterConfig(0.0), kTs, {0.0, 5.0});
  auto square = [](long k) { return (k / 10) % 2 ? 10.0 : 0.0; };
  ASSERT_EQ(firstOscillation(filter, 2000, square), 110);
  EXPECT_TRUE(filter.latch(fault::kOscillation));
  EXPECT_EQ(describeFaultFlags(filter.flags(0)), "OSCILLATION|SAFE_STATE");
  const SafetyFilter::ResetResult r = filter.reset(0);
  EXPECT_TRUE(r.ok);
  EXPECT_EQ(r.flags, fault::kOscillation);
  EXPECT_EQ(firstOscillation(filter, 2000, square), 110);
}

TEST(SafetyFilter, ADetectorWithZeroSwingIsOff) {
  SafetyConfig config = chatterConfig(0.0);
  config.oscillation_swing = 0.0;
  SafetyFilter filter(config, kTs, {0.0, 5.0});
  EXPECT_EQ(firstOscillation(filter, 2000, [](long k) { return (k / 10) % 2 ? 10.0 : 0.0; }), -1);
}

TEST(SafetyFilter, OscillationParametersAreValidatedByName) {
  auto why = [](auto change) {
    LoopConfig c;
    change(c.safety);
    try {
      c.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(why([](SafetyConfig&) {}), "accepted");
  EXPECT_NE(why([](SafetyConfig& s) { s.oscillation_swing = -1.0; }).find("safety.oscillation_swing"),
            std::string::npos);
  EXPECT_NE(why([](SafetyConfig& s) { s.oscillation_reversals = 1; }).find("safety.oscillation_reversals"),
            std::string::npos);
  EXPECT_NE(why([](SafetyConfig& s) {
              s.oscillation_reversals = kMaxOscillationReversals + 1;
            }).find("safety.oscillation_reversals"),
            std::string::npos);
  EXPECT_NE(why([](SafetyConfig& s) { s.oscillation_window = 0.0; }).find("safety.oscillation_window"),
            std::string::npos);
}
