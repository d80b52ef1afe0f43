// Ownership between the driver and the controller (tier 1): the LoopRegistry hands out weak handles, the
// LoopLink locks them for each use and notices when the driver's loop is gone; the active-goal timeline is
// the controller's and is lent to the driver's publisher. A fake LoopHost stands in for the SampleLoop.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_control/supervision/active_goal_timeline.h"
#include "xystage_control/supervision/loop_link.h"
#include "test_config.h"
#include "xystage_control/supervision/preempt_hold.h"

namespace xystage_control {
namespace {

using xystage_driver::LoopRegistry;

constexpr double kTs = 5e-5;  // s

/// Records what the controller did to the loop.
class FakeHost : public xystage_driver::LoopHost {
 public:
  bool attachController(xystage_driver::ControlLaw* law, std::string* why_not) override {
    if (refuse) {
      *why_not = "another control law is attached";
      return false;
    }
    law_ = law;
    return true;
  }
  void detachController(xystage_driver::ControlLaw* law) override {
    if (law_ == law) law_ = nullptr;
    ++detaches;
  }
  void addSampleObserver(xystage_driver::SampleObserver* o) override { observers.push_back(o); }
  void removeSampleObserver(xystage_driver::SampleObserver* o) override {
    observers.erase(std::remove(observers.begin(), observers.end(), o), observers.end());
  }
  double samplePeriod() const override { return period; }
  xystage_driver::LoopStatistics statistics() const override {
    xystage_driver::LoopStatistics s;
    s.samples = samples;
    samples += samples_per_read;  // a loop that runs on while its caller's thread is descheduled
    return s;
  }

  xystage_driver::ControlLaw* law_ = nullptr;
  std::vector<xystage_driver::SampleObserver*> observers;
  int detaches = 0;
  bool refuse = false;
  double period = kTs;
  mutable std::uint64_t samples = 0;
  std::uint64_t samples_per_read = 0;
};

class NullLaw : public xystage_driver::ControlLaw {
 public:
  void starting(const xystage_driver::Measurement&, const xystage_driver::AxisArray&) noexcept override {}
  void update(const xystage_driver::Measurement&, double, xystage_driver::ControlOutput&) noexcept override {}
  void stopping(const xystage_driver::Measurement&) noexcept override {}
};

class NullObserver : public xystage_driver::SampleObserver {
 public:
  void onSamples(const xystage_driver::Sample*, std::size_t, std::uint64_t) override {}
};

/// The setup of the LoopLink tests: a driver's loop (FakeHost) registered as /xystage/driver, and a law and an
/// observer for the controller to attach.
struct RegisteredLoop {
  LoopRegistry registry;
  std::shared_ptr<FakeHost> host = std::make_shared<FakeHost>();
  NullLaw law;
  NullObserver observer;
  RegisteredLoop() { registry.add("/xystage/driver", host); }
};

TEST(LoopRegistry, HandsOutWeakHandlesThatExpireWithTheirOwner) {
  LoopRegistry registry;
  EXPECT_TRUE(registry.find("/a").expired()) << "nothing registered";
  auto host = std::make_shared<FakeHost>();
  registry.add("/a", host);
  std::weak_ptr<xystage_driver::LoopHost> handle = registry.find("/a");
  EXPECT_EQ(handle.lock().get(), host.get());
  EXPECT_EQ(host.use_count(), 1) << "the registry must not own the loop";
  host.reset();  // the driver unloads without removing itself
  EXPECT_TRUE(handle.expired());
  EXPECT_EQ(registry.find("/a").lock(), nullptr);
}

TEST(LoopRegistry, RemoveOnlyRemovesTheNamedHost) {
  LoopRegistry registry;
  auto first = std::make_shared<FakeHost>();
  auto second = std::make_shared<FakeHost>();
  registry.add("/a", second);
  registry.remove("/a", first.get());  // a stale driver removing itself must not remove its successor
  EXPECT_EQ(registry.find("/a").lock().get(), second.get());
  registry.remove("/a", second.get());
  EXPECT_TRUE(registry.find("/a").expired());
}

TEST(LoopLink, AttachesLawAndObserverThroughTheHandleAndDetachesThem) {
  RegisteredLoop loop;
  auto& [registry, host, law, observer] = loop;
  LoopLink link("/xystage/driver", registry);
  std::string why;
  ASSERT_EQ(link.attach(&law, &observer, kTs, &why), LoopLink::Attach::kAttached) << why;
  EXPECT_EQ(host->law_, &law);
  ASSERT_EQ(host->observers.size(), 1u);
  EXPECT_TRUE(link.alive());
  EXPECT_EQ(host.use_count(), 1) << "the link keeps a weak handle only";
  EXPECT_EQ(link.attach(&law, &observer, kTs, &why), LoopLink::Attach::kRefused);
  link.detach();
  EXPECT_EQ(host->law_, nullptr);
  EXPECT_TRUE(host->observers.empty());
  EXPECT_FALSE(link.attached());
  link.detach();  // idempotent
  EXPECT_EQ(host->detaches, 1);
}

TEST(LoopLink, SaysWhyItCannotAttach) {
  LoopRegistry registry;
  NullLaw law;
  NullObserver observer;
  LoopLink link("/xystage/driver", registry);
  std::string why;
  EXPECT_EQ(link.attach(&law, &observer, kTs, &why), LoopLink::Attach::kNoLoop);
  EXPECT_EQ(why, "no sample loop '/xystage/driver' registered in this process");
  auto host = std::make_shared<FakeHost>();
  host->period = 1e-4;
  registry.add("/xystage/driver", host);
  EXPECT_EQ(link.attach(&law, &observer, kTs, &why), LoopLink::Attach::kWrongPeriod);
  EXPECT_NE(why.find("runs at 0.0001 s"), std::string::npos) << why;
  host->period = kTs;
  host->refuse = true;
  EXPECT_EQ(link.attach(&law, &observer, kTs, &why), LoopLink::Attach::kRefused);
  EXPECT_EQ(why, "cannot attach to '/xystage/driver': another control law is attached");
  EXPECT_TRUE(host->observers.empty()) << "a refused attach leaves no observer behind";
}

TEST(LoopLink, DriverUnloadedFirstIsDetectedNotDereferenced) {
  RegisteredLoop loop;
  auto& [registry, host, law, observer] = loop;
  LoopLink link("/xystage/driver", registry);
  ASSERT_EQ(link.attach(&law, &observer, kTs, nullptr), LoopLink::Attach::kAttached);
  host->samples = 7;
  xystage_driver::LoopStatistics stats;
  ASSERT_TRUE(link.statistics(&stats));
  EXPECT_EQ(stats.samples, 7u);
  // When the driver unloads (removes its entry and drops its loop) while the controller stays attached,
  registry.remove("/xystage/driver", host.get());
  host.reset();
  // then every use of the handle fails cleanly.
  EXPECT_TRUE(link.attached()) << "the controller did not detach";
  EXPECT_FALSE(link.alive());
  stats.samples = 99;
  EXPECT_FALSE(link.statistics(&stats));
  EXPECT_EQ(stats.samples, 99u) << "left untouched";
  EXPECT_FALSE(link.setActiveGoal("late"));
  EXPECT_EQ(link.goals().at(1000), "");
  link.detach();  // nothing to call
  EXPECT_FALSE(link.attached());
}

TEST(LoopLink, ActiveGoalAppliesFromTheNextSampleAndIsLentToTheDriver) {
  RegisteredLoop loop;
  auto& [registry, host, law, observer] = loop;
  auto link = std::make_unique<LoopLink>("/xystage/driver", registry);
  ASSERT_EQ(link->attach(&law, &observer, kTs, nullptr), LoopLink::Attach::kAttached);
  host->samples = 5;  // samples 0..4 ran: no goal
  ASSERT_TRUE(link->setActiveGoal("goal-a"));
  host->samples = 15;  // 5..14
  link->setActiveGoal("");
  host->samples = 18;             // 15..17
  link->setActiveGoal("goal-b");  // from sample 18 on
  // What the driver's publisher asks, through the registry:
  for (std::uint64_t i = 0; i < 5; ++i) EXPECT_EQ(registry.activeGoal("/xystage/driver", i), "") << "sample " << i;
  for (std::uint64_t i = 5; i < 15; ++i) EXPECT_EQ(registry.activeGoal("/xystage/driver", i), "goal-a") << i;
  for (std::uint64_t i = 15; i < 18; ++i) EXPECT_EQ(registry.activeGoal("/xystage/driver", i), "") << i;
  EXPECT_EQ(registry.activeGoal("/xystage/driver", 18), "goal-b");
  EXPECT_EQ(registry.activeGoal("/xystage/other", 18), "") << "another loop has no controller";
  // The controller unloads: the driver's publisher no longer sees a goal (the source was only lent).
  link.reset();
  EXPECT_EQ(registry.activeGoal("/xystage/driver", 18), "");
  EXPECT_EQ(host->law_, nullptr) << "the link detached on destruction";
}

TEST(ActiveGoalTimeline, NewestChangeAtAnEarlierIndexWinsAndOldEntriesAreForgotten) {
  ActiveGoalTimeline timeline;
  timeline.set(100, "a");
  timeline.set(200, "b");
  timeline.set(150, "c");  // replaces "b" (from 200) as well: the newest call wins
  EXPECT_EQ(timeline.at(99), "");
  EXPECT_EQ(timeline.at(120), "a");
  EXPECT_EQ(timeline.at(250), "c");
  // A long history keeps only the latest kHistory changes.
  for (std::uint64_t k = 0; k < 2 * ActiveGoalTimeline::kHistory; ++k) {
    timeline.set(1000 + 10 * k, "g" + std::to_string(k));
  }
  const std::uint64_t last = 2 * ActiveGoalTimeline::kHistory - 1;
  EXPECT_EQ(timeline.at(1000 + 10 * last + 5), "g" + std::to_string(last));
  EXPECT_EQ(timeline.at(1000 + 10 * (last - ActiveGoalTimeline::kHistory + 1)),
            "g" + std::to_string(last - ActiveGoalTimeline::kHistory + 1));
  EXPECT_EQ(timeline.at(1000), "") << "changes older than the history are forgotten";
}

}  // namespace
}  // namespace xystage_control

namespace xystage_control {
namespace {

/// A TrajectoryControlLaw attached through a LoopLink to a FakeHost; step() is one loop cycle at `index`.
struct PreemptSetup {
  RegisteredLoop loop;
  TrajectoryControlLaw law{
      xystage_control::testing::defaultGains(), {3.7e-6, 3.7e-6}, xystage_driver::ControllerMode::kFeedback};
  LoopLink link{"/xystage/driver", loop.registry};
  PreemptHold preempt{&law, &link, kTs};
  PreemptSetup() {
    std::string why;
    EXPECT_EQ(link.attach(&law, &loop.observer, kTs, &why), LoopLink::Attach::kAttached) << why;
    xystage_driver::Measurement m;
    m.position = {10e-6, 10e-6};
    law.starting(m, {5.0, 5.0});
  }
  void step(std::uint64_t index) {
    xystage_driver::Measurement m;
    m.index = index;
    m.position = {10e-6, 10e-6};
    xystage_driver::ControlOutput out;
    law.update(m, kTs, out);
    loop.host->samples = index + 1;
  }
};

}  // namespace

TEST(PreemptHold, ASecondPreemptKeepsTheFirstHoldAndItsFigure) {
  // Given a preempt received when the loop's next sample was 100, When the goal thread asks for the hold again before
  // the loop took the first (a loaded machine), Then the loop takes the first hold and the text counts 0 samples from
  // the receipt; a second offer would have replaced it and lost the figure.
  PreemptSetup s;
  s.loop.host->samples = 100;
  s.preempt.arm(xystage_driver::ControllerMode::kFeedback);
  s.preempt.onPreempt();
  s.loop.host->samples = 100;
  s.preempt.onPreempt();
  s.step(100);
  EXPECT_EQ(s.preempt.delay(),
            "; the loop held from sample 100, 0 samples after the server received the request (within 0.050 ms of "
            "loop time)");
}

TEST(PreemptHold, AHookDescheduledBeforeItsOfferSaysWhereTheOfferCame) {
  // Given a preempt received at sample 100 whose thread then was not run for 128 samples of lockstep loop time before
  // it offered the hold, Then the figure counts from the receipt and names the offer's sample, so that the gap reads
  // as the hook's thread, not the loop.
  PreemptSetup s;
  s.loop.host->samples = 100;
  s.preempt.arm(xystage_driver::ControllerMode::kFeedback);
  s.loop.host->samples_per_read = 128;
  s.preempt.onPreempt();
  s.loop.host->samples_per_read = 0;
  s.step(228);
  EXPECT_EQ(s.preempt.delay(),
            "; the loop held from sample 228, 128 samples after the server received the request (within 6.450 ms of "
            "loop time; the hold was offered at sample 228)");
}

TEST(PreemptHold, AMissingFigureSaysWhy) {
  PreemptSetup s;
  s.loop.host->samples = 40;
  s.preempt.arm(xystage_driver::ControllerMode::kFeedback);
  EXPECT_EQ(s.preempt.delay(), "; no receipt-to-hold figure: no hold was offered for this move");
  s.preempt.onPreempt();
  EXPECT_EQ(s.preempt.delay(), "; no receipt-to-hold figure: the loop had not taken the hold when the result was made");
  s.step(41);
  EXPECT_EQ(s.preempt.delay(),
            "; the loop held from sample 41, 1 samples after the server received the request (within 0.100 ms of "
            "loop time)");
}

TEST(PreemptHold, ARequestThatCameBeforeThePlayCountsFromThePlay) {
  // The request arrived while the move was prepared (before arm()): the hold offered right after play() is the
  // figure, counted from the hand-over, and the text says so.
  PreemptSetup s;
  s.loop.host->samples = 7;
  s.preempt.arm(xystage_driver::ControllerMode::kFeedback);
  s.preempt.holdBeforePlay();
  s.step(7);
  EXPECT_EQ(s.preempt.delay(),
            "; the loop held from sample 7, 0 samples after the move was handed to the loop (the request arrived "
            "while it was being prepared) (within 0.050 ms of loop time)");
}

}  // namespace xystage_control
