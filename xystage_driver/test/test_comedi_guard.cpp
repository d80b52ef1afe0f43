// Tests of the guard process's core: the heartbeat watch's decisions (pure), and ComediGuard against the fake
// NI-6221 (linked ahead of libcomedi) with a child process that runs the device like the loop and is killed
// with SIGKILL: the fake's DACs read the rest voltage within the timeout plus a poll.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <sys/mman.h>
#include <thread>

#include <gtest/gtest.h>

#include "fake_comedi/fake_comedi_shared.h"
#include "xystage_driver/comedi_guard.h"

using namespace xystage_driver;
using Event = HeartbeatWatch::Event;

namespace {
constexpr double kTimeout = 0.05;  // s
constexpr double kPoll = 1.0e-3;   // s
constexpr double kRestTol = 20.0 / 65535.0;  // V: one code of the +-10 V output range
}  // namespace

TEST(HeartbeatWatch, ArmsOnlyOnFreshBeatsAndReportsOneLossPerSilence) {
  HeartbeatWatch w(kTimeout);
  // Given a stale block left running by a killed process: the counter never moves, nothing is armed.
  EXPECT_EQ(w.update(41, HeartbeatState::kRunning, 0.0), Event::kNone);
  EXPECT_EQ(w.update(41, HeartbeatState::kRunning, 1.0), Event::kNone);
  EXPECT_FALSE(w.armed());
  // When beats arrive it arms; a silence shorter than the timeout is nothing.
  EXPECT_EQ(w.update(42, HeartbeatState::kRunning, 1.001), Event::kArmed);
  EXPECT_EQ(w.update(42, HeartbeatState::kRunning, 1.001 + 0.5 * kTimeout), Event::kNone);
  // Then a silence of the timeout is one loss, reported once.
  EXPECT_EQ(w.update(42, HeartbeatState::kRunning, 1.001 + kTimeout), Event::kLost);
  EXPECT_NEAR(w.lastSilence(), kTimeout, 1e-9);
  EXPECT_EQ(w.update(42, HeartbeatState::kRunning, 2.0), Event::kNone);
  // Beats again: resumed and armed; a clean close afterwards is reported and disarms.
  EXPECT_EQ(w.update(43, HeartbeatState::kRunning, 2.001), Event::kResumed);
  EXPECT_TRUE(w.armed());
  EXPECT_EQ(w.update(44, HeartbeatState::kClosed, 2.002), Event::kClosed);
  EXPECT_EQ(w.update(44, HeartbeatState::kClosed, 9.0), Event::kNone) << "a closed block never counts as lost";
}

TEST(GuardConfig, RejectsBadValuesNamingThem) {
  GuardConfig c;
  EXPECT_NO_THROW(c.validate());
  c.poll_period = 1.0;  // longer than the timeout
  try {
    c.validate();
    FAIL() << "accepted a poll period above the timeout";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("poll_period"), std::string::npos) << e.what();
  }
}

TEST(ComediGuard, KilledLoopProcessLeavesTheDacsAtRestWithinTheTimeout) {
  const std::string name = "comedi_fake_guard_" + std::to_string(::getpid());
  const std::string shm = "/dev/shm/fake_comedi_" + name;
  ::unlink(shm.c_str());
  ::setenv("FAKE_COMEDI_DEVICE", ("/dev/" + name).c_str(), 1);
  ::unsetenv("FAKE_COMEDI_FAULT");
  ComediConfig comedi;
  comedi.device_file = "/dev/" + name;
  ::unlink(defaultHeartbeatFile(comedi.device_file).c_str());

  // Given a child process that drives the device like the loop (8 / 6 V, one write per 50 us) ...
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ComediDevice device(comedi);
    if (!device.open(nullptr)) ::_exit(3);
    for (;;) {
      device.write({8.0, 6.0});
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
  }
  // ... and the guard watching it.
  GuardConfig config;
  config.timeout = kTimeout;
  config.poll_period = kPoll;
  ComediGuard guard(config, comedi);
  std::string why;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(guard.open(&why)) << why;
  const int fd = ::open(shm.c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  auto* block = static_cast<fake_comedi::SharedBlock*>(
      ::mmap(nullptr, sizeof(fake_comedi::SharedBlock), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0));
  ::close(fd);
  std::atomic<bool> stop{false};
  std::thread runner([&] { guard.run(stop, nullptr); });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_NEAR(block->ao_volts[0].load(), 8.0, 0.01);
  EXPECT_FALSE(guard.restWritten()) << "no action while the loop beats";

  // When the child is killed with SIGKILL (its stop ramp never runs)
  const auto killed = std::chrono::steady_clock::now();
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  // Then both DACs read the rest voltage (0 V) within the timeout plus a few polls.
  double elapsed = -1.0;
  while (std::chrono::steady_clock::now() - killed < std::chrono::seconds(2)) {
    if (std::abs(block->ao_volts[0].load()) < kRestTol && std::abs(block->ao_volts[1].load()) < kRestTol) {
      elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
      break;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  stop.store(true);
  runner.join();
  std::printf("guard: DACs at rest %.1f ms after SIGKILL (timeout %.0f ms, poll %.0f ms)\n", elapsed * 1e3,
              kTimeout * 1e3, kPoll * 1e3);
  ASSERT_GE(elapsed, 0.0) << "the DACs never reached the rest voltage";
  EXPECT_LT(elapsed, kTimeout + 0.05);
  EXPECT_TRUE(guard.restWritten());
  ::munmap(block, sizeof(fake_comedi::SharedBlock));
  ::unlink(shm.c_str());
  ::unlink(defaultHeartbeatFile(comedi.device_file).c_str());
}
