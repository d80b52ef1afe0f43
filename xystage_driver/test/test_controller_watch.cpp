// ControllerWatch: when a lost controller is reported, the rest ramp it computes, and when it asks for shutdown.
#include <gtest/gtest.h>

#include "xystage_driver/controller_watch.h"

namespace xystage_driver {
namespace {

constexpr double kVoltTolerance = 1e-12;
using Event = ControllerWatch::Event;

ControllerLossConfig rampConfig() {
  ControllerLossConfig c;
  c.ramp_to_rest = true;
  c.ramp_time = 0.5;
  c.rest_voltage = {0.0, 1.0};
  c.shutdown_after = 2.0;
  return c;
}

TEST(ControllerWatch, NoControllerEverAttachedIsNotALoss) {
  ControllerWatch w(rampConfig());
  for (int i = 0; i < 100; ++i) EXPECT_EQ(w.poll(false, i * 0.1, i * 0.1, {5.0, 5.0}), Event::kNone);
  EXPECT_FALSE(w.lost());
}

TEST(ControllerWatch, DetachAfterAttachIsReportedOnceWithItsWallTime) {
  ControllerWatch w(rampConfig());
  EXPECT_EQ(w.poll(true, 0.0, 0.0, {5.0, 5.0}), Event::kNone);
  EXPECT_EQ(w.poll(false, 1.25, 3.0, {5.0, 5.0}), Event::kLost);
  EXPECT_EQ(w.poll(false, 1.5, 3.1, {5.0, 5.0}), Event::kNone);
  EXPECT_TRUE(w.lost());
  EXPECT_DOUBLE_EQ(w.lostSinceWall(), 1.25);
}

TEST(ControllerWatch, RampGoesLinearlyFromTheLastCommandToRestInRampTime) {
  ControllerWatch w(rampConfig());
  w.poll(true, 0.0, 0.0, {8.0, 4.0});
  w.poll(false, 1.0, 10.0, {8.0, 4.0});
  EXPECT_NEAR(w.rampCommand(10.0)[0], 8.0, kVoltTolerance);
  EXPECT_NEAR(w.rampCommand(10.25)[0], 4.0, kVoltTolerance);
  EXPECT_NEAR(w.rampCommand(10.25)[1], 2.5, kVoltTolerance);
  EXPECT_FALSE(w.rampDone(10.25));
  EXPECT_NEAR(w.rampCommand(11.0)[0], 0.0, kVoltTolerance);
  EXPECT_NEAR(w.rampCommand(11.0)[1], 1.0, kVoltTolerance);
  EXPECT_TRUE(w.rampDone(10.5));
}

TEST(ControllerWatch, ShutdownIsAskedOnceAfterShutdownAfterSeconds) {
  ControllerWatch w(rampConfig());
  w.poll(true, 0.0, 0.0, {0.0, 0.0});
  EXPECT_EQ(w.poll(false, 10.0, 0.0, {0.0, 0.0}), Event::kLost);
  EXPECT_EQ(w.poll(false, 11.9, 0.0, {0.0, 0.0}), Event::kNone);
  EXPECT_EQ(w.poll(false, 12.0, 0.0, {0.0, 0.0}), Event::kShutdown);
  EXPECT_EQ(w.poll(false, 13.0, 0.0, {0.0, 0.0}), Event::kNone);
}

TEST(ControllerWatch, AControllerBackInTimeCancelsTheShutdown) {
  ControllerWatch w(rampConfig());
  w.poll(true, 0.0, 0.0, {0.0, 0.0});
  w.poll(false, 1.0, 0.0, {0.0, 0.0});
  EXPECT_EQ(w.poll(true, 2.0, 0.0, {0.0, 0.0}), Event::kReturned);
  EXPECT_FALSE(w.lost());
  EXPECT_EQ(w.poll(true, 10.0, 0.0, {0.0, 0.0}), Event::kNone);
}

TEST(ControllerWatch, ZeroShutdownAfterNeverShutsDown) {
  ControllerLossConfig c = rampConfig();
  c.shutdown_after = 0.0;
  ControllerWatch w(c);
  w.poll(true, 0.0, 0.0, {0.0, 0.0});
  w.poll(false, 1.0, 0.0, {0.0, 0.0});
  EXPECT_EQ(w.poll(false, 1e6, 0.0, {0.0, 0.0}), Event::kNone);
}

}  // namespace
}  // namespace xystage_driver
