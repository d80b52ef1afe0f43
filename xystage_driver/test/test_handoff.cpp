// Tier-1 tests of the hand-off primitives between threads: the LawSlot's ordered requests (attach,
// detach, reset) with their replies and withdrawal, and the SeqLock's torn-read protection.
#include <atomic>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "loop_test_doubles.h"
#include "xystage_driver/handoff/seqlock.h"
#include "xystage_driver/law_slot.h"
#include "xystage_driver/loop_core.h"

using namespace xystage_driver;
using namespace loop_test;

TEST(LawSlot, RequestsAreServedInTheOrderPostedEachWithItsOwnReply) {
  LawSlot slot;
  RecordingLaw law;
  LawSlot::Ticket attach = 0, reset = 0, detach = 0;
  ASSERT_TRUE(slot.post(LawSlot::Kind::kAttach, &law, &attach));
  ASSERT_TRUE(slot.post(LawSlot::Kind::kReset, nullptr, &reset));
  ASSERT_TRUE(slot.post(LawSlot::Kind::kDetach, &law, &detach));
  EXPECT_EQ(slot.claimed(), &law) << "a waiting attach claims the slot";
  std::vector<LawSlot::Kind> order;
  slot.serve([&](const LawSlot::Request& r) {
    order.push_back(r.kind);
    return LawSlot::Reply{true, static_cast<std::uint32_t>(order.size())};
  });
  ASSERT_EQ(order.size(), 3u);
  EXPECT_EQ(order[0], LawSlot::Kind::kAttach);
  EXPECT_EQ(order[1], LawSlot::Kind::kReset);
  EXPECT_EQ(order[2], LawSlot::Kind::kDetach);
  LawSlot::Reply reply;
  ASSERT_TRUE(slot.answered(reset, &reply));
  EXPECT_EQ(reply.flags, 2u);
  ASSERT_TRUE(slot.answered(detach, &reply));
  EXPECT_EQ(reply.flags, 3u);
}

TEST(LawSlot, ARefusedOrWithdrawnAttachGivesUpItsClaim) {
  LawSlot slot;
  RecordingLaw law;
  LawSlot::Ticket ticket = 0;
  ASSERT_TRUE(slot.post(LawSlot::Kind::kAttach, &law, &ticket));
  slot.serve([](const LawSlot::Request&) { return LawSlot::Reply{false, 0}; });
  EXPECT_EQ(slot.claimed(), nullptr);
  ASSERT_TRUE(slot.post(LawSlot::Kind::kAttach, &law, &ticket));
  EXPECT_TRUE(slot.withdraw(ticket, {LawSlot::Kind::kAttach, &law}));
  EXPECT_EQ(slot.claimed(), nullptr);
  int served = 0;
  slot.serve([&](const LawSlot::Request&) {
    ++served;
    return LawSlot::Reply{true, 0};
  });
  EXPECT_EQ(served, 0) << "a withdrawn request is not served";
  LawSlot::Reply reply;
  EXPECT_FALSE(slot.answered(ticket, &reply));
  // Once answered it can no longer be withdrawn.
  ASSERT_TRUE(slot.post(LawSlot::Kind::kReset, nullptr, &ticket));
  slot.serve([](const LawSlot::Request&) { return LawSlot::Reply{true, 0}; });
  EXPECT_FALSE(slot.withdraw(ticket, {LawSlot::Kind::kReset, nullptr}));
}

TEST(LawSlot, AFullQueueRefusesTheNextRequest) {
  LawSlot slot;
  LawSlot::Ticket ticket = 0;
  for (int k = 0; k < 8; ++k) ASSERT_TRUE(slot.post(LawSlot::Kind::kReset, nullptr, &ticket)) << k;
  EXPECT_FALSE(slot.post(LawSlot::Kind::kReset, nullptr, &ticket));
  slot.serve([](const LawSlot::Request&) { return LawSlot::Reply{true, 0}; });
  EXPECT_TRUE(slot.post(LawSlot::Kind::kReset, nullptr, &ticket));
}

TEST(LawSlot, TheCoreStartsALawWhoseAttachWasFollowedByAResetInTheSameCycle) {
  // Regression (LoopCore level): attach, then reset, both waiting for the next cycle: the old single-slot
  // mailbox kept only the reset, the law never started and was never attached.
  ScriptedDevice device;
  device.open(nullptr);
  LoopCore core(device, LoopConfig{});
  core.cycle();
  RecordingLaw law;
  LawSlot::Ticket attach = 0, reset = 0;
  ASSERT_TRUE(core.attachable(&law, nullptr));
  ASSERT_TRUE(core.slot().post(LawSlot::Kind::kAttach, &law, &attach));
  ASSERT_TRUE(core.slot().post(LawSlot::Kind::kReset, nullptr, &reset));
  core.cycle();
  EXPECT_EQ(law.starts, 1);
  EXPECT_EQ(law.start_index, 1u);
  EXPECT_EQ(law.updates, 1);
  LawSlot::Reply reply;
  ASSERT_TRUE(core.slot().answered(attach, &reply));
  EXPECT_TRUE(reply.ok);
  ASSERT_TRUE(core.slot().answered(reset, &reply));
  EXPECT_TRUE(reply.ok);
  EXPECT_EQ(core.slot().claimed(), &law);
  RecordingLaw other;
  std::string why;
  EXPECT_FALSE(core.attachable(&other, &why));
  EXPECT_NE(why.find("another control law"), std::string::npos) << why;
}

TEST(SeqLock, AReaderNeverSeesAHalfWrittenValue) {
  struct Pair {
    std::uint64_t a, b, c;
  };
  SeqLock<Pair> lock(Pair{0, 0, 0});
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t k = 1; k <= 200000; ++k) lock.write(Pair{k, 2 * k, 3 * k});
    done.store(true);
  });
  std::uint64_t torn = 0, reads = 0, last = 0, backwards = 0;
  while (!done.load()) {
    const Pair p = lock.read();
    ++reads;
    if (p.b != 2 * p.a || p.c != 3 * p.a) ++torn;
    if (p.a < last) ++backwards;
    last = p.a;
  }
  writer.join();
  EXPECT_EQ(torn, 0u) << "of " << reads << " reads";
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(lock.version(), 200000u);
  EXPECT_EQ(lock.read().a, 200000u);
}
