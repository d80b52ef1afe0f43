// MasterWatch: when a lost ROS master is reported, when it counts as back, when the stack is shut down; the
// config's rules; and the loop's side (a latched MASTER_LOST holds the output and stops the law until a reset).
#include <gtest/gtest.h>

#include <string>

#include "xystage_driver/loop_core.h"
#include "xystage_driver/master_watch.h"
#include "xystage_driver/safety_filter.h"
#include "xystage_driver/simulated_stage.h"
#include "xystage_params/config_error.h"

namespace xystage_driver {
namespace {

constexpr double kVoltTolerance = 1e-12;
using Event = MasterWatch::Event;

MasterLossConfig config() {
  MasterLossConfig c;
  c.check_period = 0.2;
  c.check_timeout = 1.0;
  c.shutdown_after = 3.0;
  return c;
}

MasterProbe answered(MasterCheck c) {
  MasterProbe p;
  p.last = c;
  return p;
}

TEST(MasterWatch, NothingHappensWhileTheMasterListsThisNode) {
  MasterWatch w(config());
  EXPECT_EQ(w.poll(MasterProbe{}, 0.0), Event::kNone);  // before the first check: healthy
  for (int i = 0; i < 100; ++i) EXPECT_EQ(w.poll(answered(MasterCheck::kRegistered), 0.1 * i), Event::kNone);
  EXPECT_FALSE(w.lost());
}

TEST(MasterWatch, AKilledMasterIsALossReportedOnceWithItsWallTime) {
  MasterWatch w(config());
  w.poll(answered(MasterCheck::kRegistered), 0.0);
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnreachable), 1.25), Event::kLost);
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnreachable), 1.5), Event::kNone);
  EXPECT_TRUE(w.lost());
  EXPECT_DOUBLE_EQ(w.lostSinceWall(), 1.25);
  EXPECT_EQ(w.firstCause(), MasterCheck::kUnreachable);
}

TEST(MasterWatch, ARestartedMasterDoesNotKnowUsAndTheStackShutsDownAfterShutdownAfter) {
  // Given a master killed at 1 s and restarted (answering, without our registration) at 2 s
  MasterWatch w(config());
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnreachable), 1.0), Event::kLost);
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnregistered), 2.0), Event::kNone);
  EXPECT_EQ(w.cause(), MasterCheck::kUnregistered);
  EXPECT_EQ(w.firstCause(), MasterCheck::kUnreachable);
  // Then the shutdown comes 3 s after the loss began, once
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnregistered), 3.99), Event::kNone);
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnregistered), 4.0), Event::kShutdown);
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnregistered), 5.0), Event::kNone);
}

TEST(MasterWatch, AMasterBackWithOurRegistrationBeforeShutdownAfterCancelsTheShutdown) {
  MasterWatch w(config());
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnreachable), 1.0), Event::kLost);
  EXPECT_EQ(w.poll(answered(MasterCheck::kRegistered), 2.5), Event::kReturned);
  EXPECT_FALSE(w.lost());
  for (int i = 0; i < 100; ++i) EXPECT_EQ(w.poll(answered(MasterCheck::kRegistered), 2.5 + 0.1 * i), Event::kNone);
  // A second loss counts its own shutdown_after
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnreachable), 20.0), Event::kLost);
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnreachable), 22.9), Event::kNone);
  EXPECT_EQ(w.poll(answered(MasterCheck::kUnreachable), 23.0), Event::kShutdown);
}

TEST(MasterWatch, ACheckThatHangsLongerThanCheckTimeoutIsALoss) {
  MasterWatch w(config());
  MasterProbe p = answered(MasterCheck::kRegistered);
  p.pending_since = 10.0;
  EXPECT_EQ(w.poll(p, 10.9), Event::kNone);
  EXPECT_EQ(w.poll(p, 11.01), Event::kLost);
  EXPECT_EQ(w.cause(), MasterCheck::kTimedOut);
  p.pending_since = -1.0;  // the hung check finally answered: registered
  EXPECT_EQ(w.poll(p, 12.0), Event::kReturned);
}

TEST(MasterLossConfig, RulesNameTheirFields) {
  auto refused = [](MasterLossConfig c) -> std::string {
    try {
      c.validate();
    } catch (const xystage_params::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(refused(config()), "");
  MasterLossConfig c = config();
  c.check_period = 0.0;
  EXPECT_NE(refused(c).find("check_period"), std::string::npos) << refused(c);
  c = config();
  c.check_timeout = 0.1;  // below check_period
  EXPECT_NE(refused(c).find("check_timeout"), std::string::npos) << refused(c);
  c = config();
  c.shutdown_after = -1.0;
  EXPECT_NE(refused(c).find("shutdown_after"), std::string::npos) << refused(c);
  c = config();
  c.shutdown_after = 0.0;  // at once: no check could tell a blip from a loss
  EXPECT_NE(refused(c).find("shutdown_after"), std::string::npos) << refused(c);
}

class HoldingLaw : public ControlLaw {
 public:
  void starting(const Measurement&, const AxisArray&) noexcept override { ++starts; }
  void update(const Measurement&, double, ControlOutput& out) noexcept override {
    ++updates;
    voltage += 0.01;  // a command that keeps moving while the law runs
    out.command = {voltage, voltage};
  }
  void stopping(const Measurement&) noexcept override { ++stops; }
  int starts = 0, updates = 0, stops = 0;
  double voltage = 2.0;
};

TEST(LoopCoreLatch, ALatchedMasterLossStopsTheLawHoldsTheOutputAndClearsOnReset) {
  // Given a law driving the simulated stage
  SimulatedStage stage(SimulatorConfig::ideal());
  ASSERT_TRUE(stage.open(nullptr));
  LoopCore core(stage, LoopConfig{});
  HoldingLaw law;
  LawSlot::Ticket ticket = 0;
  ASSERT_TRUE(core.slot().post(LawSlot::Kind::kAttach, &law, &ticket));
  for (int i = 0; i < 10; ++i) core.cycle();
  ASSERT_EQ(law.updates, 10);
  // When the driver latches MASTER_LOST
  ASSERT_TRUE(core.slot().post(LawSlot::Kind::kLatch, nullptr, &ticket, fault::kMasterLost));
  const Sample first = core.cycle();
  const double held = first.command[0];
  // Then from that sample on: safe state, MASTER_LOST in the flags, the law stopped, the output constant
  LawSlot::Reply reply;
  ASSERT_TRUE(core.slot().answered(ticket, &reply));
  EXPECT_TRUE(reply.ok);
  EXPECT_TRUE(first.flags & fault::kMasterLost);
  EXPECT_TRUE(first.flags & fault::kSafeState);
  EXPECT_EQ(law.stops, 1);
  for (int i = 0; i < 100; ++i) {
    const Sample s = core.cycle();
    EXPECT_NEAR(s.command[0], held, kVoltTolerance);
  }
  EXPECT_EQ(law.updates, 10);
  EXPECT_EQ(describeFaultFlags(fault::kMasterLost | fault::kSafeState), "MASTER_LOST|SAFE_STATE");
  // And a reset (the master back) clears it and restarts the law
  ASSERT_TRUE(core.slot().post(LawSlot::Kind::kReset, nullptr, &ticket));
  const Sample after = core.cycle();
  ASSERT_TRUE(core.slot().answered(ticket, &reply));
  EXPECT_TRUE(reply.ok);
  EXPECT_EQ(reply.flags, fault::kMasterLost);
  EXPECT_FALSE(after.flags & (fault::kMasterLost | fault::kSafeState));
  EXPECT_EQ(law.starts, 2);
  EXPECT_EQ(law.updates, 11);
}

}  // namespace
}  // namespace xystage_driver
