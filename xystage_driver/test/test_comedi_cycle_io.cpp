// The comedi backend's per-cycle I/O through the fake NI-6221: one comedi_do_insnlist per direction (insn_list)
// against one call per channel (per_channel), the same codes either way, errors that name the list, and the
// fake's instruction lists executed as comedi.h defines them (INSN_READ / INSN_WRITE / INSN_BITS, in order, the
// first failure ending the list).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "fake_comedi_fixture.h"
#include "xystage_driver/testing/counting_allocator.h"  // defines operator new for this binary

using namespace xystage_driver;
using namespace fake_comedi_test;

namespace {
class FakeComediIo : public FakeComedi, public ::testing::WithParamInterface<const char*> {};
}  // namespace

TEST_P(FakeComediIo, ACycleIsOneCallPerDirectionInAListAndOnePerChannelOtherwise) {
  ComediDevice device(config(GetParam()));
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  const int per_direction = std::string(GetParam()) == "insn_list" ? 1 : kAxisCount;
  EXPECT_EQ(device.callsPerRead(), per_direction);
  EXPECT_EQ(device.callsPerWrite(), per_direction);
  // Given the device open; when it runs 100 cycles; then the fake counted exactly that many calls.
  const std::uint64_t before = block().io_calls.load();
  DeviceReading reading;
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(device.read(reading));
    ASSERT_TRUE(device.write({5.0, 2.0}));
  }
  EXPECT_EQ(block().io_calls.load() - before, 100u * 2u * per_direction);
  EXPECT_EQ(block().ao_writes[0].load(), 100u) << "every cycle wrote AO0 once";
  EXPECT_EQ(block().ao_writes[1].load(), 100u);
}

TEST_P(FakeComediIo, WritesReachTheDacsCalibratedAndReadsFollowThePlant) {
  ComediDevice device(config(GetParam()));
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  // Given X 6 V and Y 2 V held for 0.3 s; then the DACs hold them and the reading is the plant's position.
  const DeviceReading reading = run(device, {6.0, 2.0}, 0.3);
  EXPECT_NEAR(block().ao_volts[0].load(), 6.0, kCalibratedOutputTol);
  EXPECT_NEAR(block().ao_volts[1].load(), 2.0, kCalibratedOutputTol);
  const double tol = kAiLsbPosition + 4.0e-9;
  EXPECT_NEAR(reading.position[0], block().true_position[0].load(), tol);
  EXPECT_NEAR(reading.position[1], block().true_position[1].load(), tol);
  EXPECT_GT(reading.position[0], 2.5 * reading.position[1]) << "AI0 reads X";
}

TEST_P(FakeComediIo, ReadAndWriteAllocateNothing) {
  ComediDevice device(config(GetParam()));
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  DeviceReading reading;
  device.read(reading);  // the fake's plant allocates nothing either, but its first step is outside the count
  const std::uint64_t before = xystage_driver::testing::g_allocations.load();
  xystage_driver::testing::g_count_allocations = true;
  for (int i = 0; i < 200; ++i) {
    device.read(reading);
    device.write({3.0, 4.0});
  }
  xystage_driver::testing::g_count_allocations = false;
  EXPECT_EQ(xystage_driver::testing::g_allocations.load() - before, 0u);
}

INSTANTIATE_TEST_SUITE_P(BothStyles, FakeComediIo, ::testing::Values("insn_list", "per_channel"));

TEST_F(FakeComedi, AFailedReadListIsADeviceErrorNamingTheListWithBothPositionsUnreadable) {
  ComediDevice device(config("insn_list"));
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  DeviceReading reading = readFailingOn(device, 1);
  EXPECT_TRUE(reading.status & fault::kDeviceError);
  // The kernel's list ioctl says only that the list failed: no position of that call is trusted.
  EXPECT_TRUE(std::isnan(reading.position[0]));
  EXPECT_TRUE(std::isnan(reading.position[1]));
  EXPECT_EQ(device.takeIoErrorDetail(), "comedi " + device_file_ +
                                            ": comedi_do_insnlist of the cycle's reads (analog-input subdevice 0 "
                                            "channels 0,1) failed (Input/output error)");
  EXPECT_TRUE(device.read(reading));
  EXPECT_TRUE(std::isfinite(reading.position[1]));
}

TEST_F(FakeComedi, AFailedWriteListIsNamedAfterTheNextGoodWrites) {
  ComediDevice device(config("insn_list"));
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  writeFailingTwiceOn(device, 1, 1);
  EXPECT_EQ(device.takeIoErrorDetail(), "comedi " + device_file_ +
                                            ": comedi_do_insnlist of the cycle's writes (analog-output subdevice 1 "
                                            "channels 0,1) failed (Input/output error) (2 failed calls)");
}

TEST_F(FakeComedi, TheFakesInstructionListRunsInOrderAndStopsAtTheFirstFailure) {
  ComediDevice device(config());  // opens the fake's device (the block exists)
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  comedi_t* it = comedi_open(device_file_.c_str());
  ASSERT_NE(it, nullptr);
  ASSERT_EQ(comedi_dio_config(it, 2, 3, COMEDI_OUTPUT), 1);
  // Given a list: AO0 <- code 40000, the DIO lines 3 (an output) and 5 (an input) set, AI0 read.
  lsampl_t ao = 40000, ai = 0;
  lsampl_t bits[2] = {(1u << 3) | (1u << 5), (1u << 3) | (1u << 5)};
  comedi_insn insns[3] = {};
  insns[0].insn = INSN_WRITE, insns[0].n = 1, insns[0].data = &ao, insns[0].subdev = 1;
  insns[0].chanspec = CR_PACK(0, 0, AREF_GROUND);
  insns[1].insn = INSN_BITS, insns[1].n = 2, insns[1].data = bits, insns[1].subdev = 2;
  insns[2].insn = INSN_READ, insns[2].n = 1, insns[2].data = &ai, insns[2].subdev = 0;
  insns[2].chanspec = CR_PACK(0, 0, AREF_DIFF);
  comedi_insnlist list{3, insns};
  // Then all three run, in one call, and INSN_BITS hands back the lines' state: only the output line changed.
  const std::uint64_t calls = block().io_calls.load();
  EXPECT_EQ(comedi_do_insnlist(it, &list), 3);
  EXPECT_EQ(block().io_calls.load() - calls, 1u);
  EXPECT_EQ(block().ao_code[0].load(), 40000u);
  EXPECT_EQ(bits[1], 1u << 3);
  EXPECT_EQ(block().dio_state.load() & ((1u << 3) | (1u << 5)), 1u << 3);
  EXPECT_GT(ai, 0u);
  // Given AO0 unwritable; then the list fails with errno EIO, and nothing after the failing instruction ran.
  insns[0].insn = INSN_READ, insns[0].subdev = 0, insns[0].chanspec = CR_PACK(1, 0, AREF_DIFF);  // AI1 first
  insns[1] = comedi_insn{};
  insns[1].insn = INSN_WRITE, insns[1].n = 1, insns[1].data = &ao, insns[1].subdev = 1;
  ao = 20000;
  const std::uint64_t conversions = block().ai_conversions.load();
  block().faults.write_error_channel_plus_one.store(0 + 1);
  EXPECT_EQ(comedi_do_insnlist(it, &list), -1);
  EXPECT_EQ(comedi_errno(), EIO);
  EXPECT_EQ(block().ai_conversions.load() - conversions, 1u) << "AI1 ran, AI0 after the failure did not";
  EXPECT_EQ(block().ao_code[0].load(), 40000u);
  // An instruction the board has no subdevice for is refused (EINVAL).
  block().faults.write_error_channel_plus_one.store(0);
  comedi_insn bad{};
  bad.insn = INSN_READ, bad.n = 1, bad.data = &ai, bad.subdev = 1;  // reading the AO subdevice
  comedi_insnlist bad_list{1, &bad};
  EXPECT_EQ(comedi_do_insnlist(it, &bad_list), -1);
  EXPECT_EQ(comedi_errno(), EINVAL);
  comedi_close(it);
}

TEST_F(FakeComedi, TheFakesLatenciesKeepEachCallAndConversionBusy) {
  // Given 20 us per call and 30 us per conversion (read by the fake at comedi_open).
  ComediDevice list_device(config("insn_list")), channel_device(config("per_channel"));
  std::string why;
  ::setenv("FAKE_COMEDI_CALL_LATENCY", "20e-6", 1);
  ::setenv("FAKE_COMEDI_CONVERSION_LATENCY", "30e-6", 1);
  ASSERT_TRUE(list_device.open(&why)) << why;
  ASSERT_TRUE(channel_device.open(&why)) << why;
  ::unsetenv("FAKE_COMEDI_CALL_LATENCY");
  ::unsetenv("FAKE_COMEDI_CONVERSION_LATENCY");
  auto read_time = [](ComediDevice& d) {
    DeviceReading reading;
    d.read(reading);  // the plant's first step outside the measurement
    double fastest = 1.0;  // the least disturbed of 50 reads (the machine is shared)
    for (int i = 0; i < 50; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      d.read(reading);
      fastest = std::min(fastest, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return fastest;
  };
  // One list: 1 call + 2 conversions = 80 us; per channel: 2 calls + 2 conversions = 100 us (at least).
  const double list = read_time(list_device), channel = read_time(channel_device);
  EXPECT_GE(list, 80e-6);
  EXPECT_GE(channel, 100e-6);
  EXPECT_GT(channel - list, 15e-6) << "the list saves one call's latency per read";
}
