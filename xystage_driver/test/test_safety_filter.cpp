// Tier-1 tests of the safety rules on their own, sample by sample, with the numbers at their edges.
#include <cmath>

#include <gtest/gtest.h>

#include "xystage_driver/safety_filter.h"

using namespace xystage_driver;

namespace {
constexpr double kTs = 5e-5;          // s
constexpr double kVoltTol = 1e-12;    // V
constexpr double kNanoVolt = 1e-9;    // V

DeviceReading at(double x, double y, std::uint32_t status = 0) {
  DeviceReading r;
  r.position = {x, y};
  r.status = status;
  return r;
}
}  // namespace

TEST(SafetyFilter, ASlewStepOfExactlySlewRateTimesTsPassesAndOneNanovoltMoreIsLimited) {
  SafetyConfig config;
  config.slew_rate = 2.0e4;  // V/s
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
}
