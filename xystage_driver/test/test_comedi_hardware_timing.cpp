// Hardware-timed sampling (comedi/timing: hardware) through the fake NI-6221's scan clock: every sample is the
// board's scan of its index (its sampling instant k Ts, whatever the loop thread's timing), a late cycle shows as
// skipped indices flagged SCAN_BACKLOG, an overflow of the board's buffer faults ACQUISITION_OVERRUN naming the
// reason, and a CPU hog beside the loop moves no sampling instant.
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "fake_comedi_fixture.h"
#include "xystage_driver/sample_loop.h"

extern "C" int fake_comedi_scan(std::uint64_t k, std::uint64_t* step, lsampl_t* codes, int n);

using namespace xystage_driver;
using namespace fake_comedi_test;

namespace {
constexpr double kPeriod = 5e-5;

class Recorder final : public SampleObserver {
 public:
  void onSamples(const Sample* s, std::size_t n, std::uint64_t lost) override {
    std::lock_guard<std::mutex> lock(mutex_);
    samples_.insert(samples_.end(), s, s + n);
    lost_ += lost;
  }
  std::vector<Sample> samples() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }
  std::uint64_t lost() const { return lost_; }

 private:
  mutable std::mutex mutex_;
  std::vector<Sample> samples_;
  std::uint64_t lost_ = 0;
};

/// Holds the output and, once, stalls `stall` s at sample `at` (a late cycle of the loop thread).
class StallingLaw final : public ControlLaw {
 public:
  StallingLaw(std::uint64_t at, double stall) : at_(at), stall_(stall) {}
  void starting(const Measurement&, const AxisArray& last) noexcept override { hold_ = last; }
  void update(const Measurement& m, double, ControlOutput& out) noexcept override {
    out.command = hold_;
    out.reference = m.position;
    if (!stalled_ && m.index >= at_) {
      stalled_ = true;
      const std::int64_t until = monotonicNanoseconds() + static_cast<std::int64_t>(stall_ * 1e9);
      while (monotonicNanoseconds() < until) {
      }
    }
  }
  void stopping(const Measurement&) noexcept override {}

 private:
  std::uint64_t at_;
  double stall_;
  bool stalled_ = false;
  AxisArray hold_{};
};

class HardwareTiming : public FakeComedi {
 protected:
  ComediConfig hardwareConfig() const {
    ComediConfig c = config();
    c.timing = "hardware";
    c.calibration = "none";  // codes -> volts is comedi_to_phys: the test recomputes it exactly
    c.sample_period = kPeriod;
    return c;
  }
  static LoopConfig loopConfig(bool realtime_priority) {
    LoopConfig c;
    c.sample_period = kPeriod;
    c.pacing = Pacing::kRealtime;
    c.realtime_priority = realtime_priority;
    c.lock_memory = false;
    c.safety.stuck_samples = 0;
    return c;
  }
  // Checks every sample against the board's scan of its index; returns the late cycles (samples with a backlog).
  std::uint64_t expectEverySampleIsItsScan(const std::vector<Sample>& samples, std::uint64_t* skipped_total) {
    const comedi_range range{-10.0, 10.0, UNIT_volt};
    std::uint64_t late = 0, checked = 0, first_step = 0;
    *skipped_total = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const Sample& s = samples[i];
      {
        // The first cycle's gap is from the loop's start (index 0 would be the first scan).
        const std::uint64_t gap = i > 0 ? s.index - samples[i - 1].index : s.index + 1;
        // Then every gap in the indices is accounted for in the flags, sample for sample.
        EXPECT_EQ(gap - 1, s.skipped_before) << "sample " << s.index;
        if (gap > 1) {
          ++late;
          *skipped_total += gap - 1;
          EXPECT_TRUE(s.flags & fault::kScanBacklog) << "sample " << s.index;
          EXPECT_TRUE(s.flags & fault::kSamplesSkipped) << "sample " << s.index;
        } else {
          EXPECT_FALSE(s.flags & fault::kScanBacklog) << "sample " << s.index;
        }
      }
      if (s.flags & fault::kSafeState) continue;
      std::uint64_t step = 0;
      lsampl_t codes[2];
      // The loop's first index is 0 and the board's first scan is scan 0: sample k must be scan k.
      if (!fake_comedi_scan(s.index, &step, codes, 2)) continue;
      if (checked == 0) first_step = step - s.index;
      // And the sample is the board's scan of its index: its codes, sampled at plant step first + k (k Ts).
      EXPECT_EQ(step, first_step + s.index);
      comedi_range r = range;
      for (int a = 0; a < 2; ++a) {
        const double expected = 5.0e-6 * comedi_to_phys(codes[a], &r, 65535) - 5.0e-6;
        EXPECT_NEAR(s.position[a], expected, 1e-15) << "sample " << s.index << " axis " << a;
      }
      ++checked;
      if (::testing::Test::HasFailure()) break;  // the first wrong sample says it all
    }
    EXPECT_GT(checked, samples.size() / 2) << "most samples checked against their scans";
    return late;
  }
};
}  // namespace

TEST_F(HardwareTiming, TheBoardsScanClockPacesTheLoopAndALateCycleIsAccountedForInTheFlags) {
  ComediDevice device(hardwareConfig(), false);
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  EXPECT_NE(device.setupSummary().find("hardware-timed: AI command, scan clock 50000 ns"), std::string::npos)
      << device.setupSummary();
  ASSERT_NE(device.scanSource(), nullptr);
  SampleLoop loop(device, loopConfig(false));
  Recorder recorder;
  loop.addSampleObserver(&recorder);
  // Given the loop on the board's clock with a law that is late by 10 periods once, at sample 2000.
  StallingLaw law(2000, 10 * kPeriod);
  ASSERT_TRUE(loop.start(&why)) << why;
  ASSERT_TRUE(loop.setVoltageCommand({4.0, 2.0}, &why)) << why;
  ASSERT_TRUE(loop.attachController(&law, &why)) << why;
  ASSERT_TRUE(loop.waitForSamples(8000, 10.0));
  loop.detachController(&law);
  loop.stop();
  const std::vector<Sample> samples = recorder.samples();
  ASSERT_GT(samples.size(), 500u) << "too few cycles to check (the loop runs at normal priority on a shared machine)";
  // Then the indices are the scan numbers, every gap flagged, and the stall shows as one backlog of >= 9 scans.
  std::uint64_t skipped = 0;
  const std::uint64_t late = expectEverySampleIsItsScan(samples, &skipped);
  EXPECT_GE(late, 1u);
  EXPECT_GE(skipped, 9u);
  const TimingStatistics t = loop.timing();
  EXPECT_TRUE(t.hardware_timed);
  EXPECT_GE(t.scans_behind_max, 9u);
  EXPECT_EQ(t.backlog_events, late);
  EXPECT_EQ(loop.statistics().skipped_samples, skipped);
  EXPECT_FALSE(t.acquisition_failed);
  EXPECT_EQ(loop.statistics().fault_flags & fault::kFaultMask, 0u) << describeFaultFlags(loop.statistics().fault_flags);
  std::printf("hardware timing: %zu samples, %llu late cycles, %llu scans skipped, largest backlog %llu\n",
              samples.size(), static_cast<unsigned long long>(late), static_cast<unsigned long long>(skipped),
              static_cast<unsigned long long>(t.scans_behind_max));
}

TEST_F(HardwareTiming, ABufferOverflowFaultsAcquisitionOverrunNamingTheReason) {
  ::setenv("FAKE_COMEDI_BUFFER_SIZE", "400", 1);  // 100 scans of 2 x 16 bit: 5 ms
  ComediDevice device(hardwareConfig(), false);
  std::string why;
  const bool opened = device.open(&why);
  ::unsetenv("FAKE_COMEDI_BUFFER_SIZE");
  ASSERT_TRUE(opened) << why;
  SampleLoop loop(device, loopConfig(false));
  Recorder recorder;
  loop.addSampleObserver(&recorder);
  // Given a law that stalls 20 ms (400 scans) once: the board's buffer holds 100.
  StallingLaw law(1000, 0.02);
  ASSERT_TRUE(loop.start(&why)) << why;
  ASSERT_TRUE(loop.attachController(&law, &why)) << why;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!(loop.statistics().fault_flags & fault::kAcquisitionOverrun) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // Then the loop latches ACQUISITION_OVERRUN in its safe state, and the device names the overflow.
  const std::uint32_t flags = loop.statistics().fault_flags;
  EXPECT_TRUE(flags & fault::kAcquisitionOverrun) << describeFaultFlags(flags);
  EXPECT_TRUE(flags & fault::kSafeState) << describeFaultFlags(flags);
  const std::string detail = device.takeIoErrorDetail();
  EXPECT_NE(detail.find("analog-input acquisition overrun: the board's buffer (100 scans) overflowed"),
            std::string::npos)
      << detail;
  // And the loop goes on (on the wall clock) holding its safe output.
  const std::uint64_t before = loop.statistics().samples;
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_GT(loop.statistics().samples, before + 100);
  EXPECT_TRUE(loop.timing().acquisition_failed);
  EXPECT_NE(describeFaultFlags(flags).find("ACQUISITION_OVERRUN"), std::string::npos);
  loop.detachController(&law);
  loop.stop();
}

TEST_F(HardwareTiming, ACpuHogBesideTheLoopMovesNoSamplingInstant) {
  ComediDevice device(hardwareConfig(), false);
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  // The loop at normal priority (SCHED_OTHER) so that the hog does make it late.
  SampleLoop loop(device, loopConfig(false));
  Recorder recorder;
  loop.addSampleObserver(&recorder);
  ASSERT_TRUE(loop.start(&why)) << why;
  ASSERT_TRUE(loop.setVoltageCommand({5.0, 3.0}, &why)) << why;
  // Given two busy threads (nice 0, as the loop) beside it for 1 s.
  std::atomic<bool> stop{false};
  std::vector<std::thread> hogs;
  for (int i = 0; i < 2; ++i) {
    hogs.emplace_back([&stop] {
      volatile double x = 1.0;
      while (!stop.load(std::memory_order_relaxed)) x = std::sqrt(x + 1.0);
    });
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  stop.store(true);
  for (auto& h : hogs) h.join();
  loop.stop();
  const std::vector<Sample> samples = recorder.samples();
  ASSERT_GT(samples.size(), 200u) << "too few cycles to check";
  // Then every sample is still its scan (sampled at k Ts by the board), and every late cycle is in the flags.
  std::uint64_t skipped = 0;
  const std::uint64_t late = expectEverySampleIsItsScan(samples, &skipped);
  EXPECT_EQ(samples.back().index + 1, samples.size() + skipped + recorder.lost())
      << "no index unaccounted for";
  EXPECT_GT(late, 0u) << "the hog made the loop late (else this test shows nothing)";
  std::printf("CPU hog: %zu samples in 1 s, %llu late cycles, %llu scans skipped, largest backlog %llu, lost %llu\n",
              samples.size(), static_cast<unsigned long long>(late), static_cast<unsigned long long>(skipped),
              static_cast<unsigned long long>(loop.timing().scans_behind_max),
              static_cast<unsigned long long>(recorder.lost()));
}

// Hardware-timed, a cycle's inputs come from the scan stream by poll and read (no ioctl) and its outputs go in one
// instruction list: one ioctl per cycle.
TEST_F(HardwareTiming, ACycleMakesOneIoctl) {
  ComediDevice device(hardwareConfig(), false);
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  SampleLoop loop(device, loopConfig(false));
  ASSERT_TRUE(loop.start(&why)) << why;
  ASSERT_TRUE(loop.waitForSamples(200, 10.0));
  auto cyclesRun = [&] {
    const LoopStatistics s = loop.statistics();
    return s.samples - s.skipped_samples;  // indices run (the others were skipped in a backlog)
  };
  const std::uint64_t calls = block().io_calls.load();
  const std::uint64_t cycles = cyclesRun();
  ASSERT_TRUE(loop.waitForSamples(cycles + 4000, 10.0));
  const std::uint64_t ran = cyclesRun() - cycles;
  const std::uint64_t made = block().io_calls.load() - calls;
  loop.stop();
  // (a cycle may have started before the first count or ended after the second)
  EXPECT_NEAR(static_cast<double>(made), static_cast<double>(ran), 2.0) << made << " ioctls in " << ran << " cycles";
}
