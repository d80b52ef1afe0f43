// Tier-2 tests of the comedi backend through the fake NI-6221 (test/fake_comedi, linked ahead of
// libcomedi so that its comedi_* functions shadow the real ones): open, subdevices, ranges, soft
// calibration, channel order and sign of reads and writes, and the faults the fake can produce.
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "fake_comedi_fixture.h"

using namespace xystage_driver;

using fake_comedi_test::FakeComedi;
using namespace fake_comedi_test;

TEST_F(FakeComedi, OpensTheNi6221WithItsAnalogSubdevicesTenVoltRangesAndSoftCalibration) {
  ComediDevice device(config());
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  EXPECT_EQ(block().magic, fake_comedi::kMagic) << "the fake libcomedi is not the one in use";
  const std::string summary = device.setupSummary();
  EXPECT_NE(summary.find("AI subdevice 0 channels 0,1 range 0 [-10, 10] V"), std::string::npos) << summary;
  EXPECT_NE(summary.find("AO subdevice 1 channels 0,1 range 0 [-10, 10] V"), std::string::npos) << summary;
  EXPECT_NE(summary.find("softcal /var/lib/comedi/calibrations/ni_pcimio_pci-6221_" + name_), std::string::npos)
      << summary;
}

TEST_F(FakeComedi, WritesReachTheDacsInChannelOrderAndCalibrated) {
  ComediDevice device(config());
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  // Given X 5 V and Y 2 V; when written; then AO0 outputs 5 V and AO1 2 V to the calibration's accuracy.
  ASSERT_TRUE(device.write({5.0, 2.0}));
  EXPECT_NEAR(block().ao_volts[0].load(), 5.0, kCalibratedOutputTol);
  EXPECT_NEAR(block().ao_volts[1].load(), 2.0, kCalibratedOutputTol);
  EXPECT_EQ(block().ao_writes[0].load(), 1u);
  // Without calibration the board's own gain and offset error shows (it would be 22 nm of position).
  ComediConfig nominal = config();
  nominal.calibration = "none";
  ComediDevice uncalibrated(nominal);
  ASSERT_TRUE(uncalibrated.open(&why)) << why;
  ASSERT_TRUE(uncalibrated.write({5.0, 2.0}));
  EXPECT_NEAR(block().ao_volts[0].load() - 5.0, -kUncalibratedOutputError, 0.5 * kAoLsb);
}

TEST_F(FakeComedi, ReadsTheSimulatedStageThroughTheAdcWithTheRightSignAndChannels) {
  ComediDevice device(config());
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  // Given X held at 6 V and Y at 2 V for 0.4 s of wall time (creep and transients settle to ~1 %).
  const DeviceReading reading = run(device, {6.0, 2.0}, 0.4);
  const double x_true = block().true_position[0].load(), y_true = block().true_position[1].load();
  // Then the stage moved the right way on the right axis: about the DC gain (3.715 / 3.664 um/V) times the
  // voltage, less on the rising branch of the 12 % hysteresis loop (the lower the voltage, the more).
  EXPECT_NEAR(x_true, 6.0 * 3.715e-6, 0.15 * 6.0 * 3.715e-6);
  EXPECT_NEAR(y_true, 2.0 * 3.664e-6, 0.35 * 2.0 * 3.664e-6);
  EXPECT_GT(x_true, 2.5 * y_true) << "AO0 drives X, AO1 drives Y";
  std::printf("plant after 0.4 s at 6 / 2 V: X %.4f um, Y %.4f um; backend read %.4f / %.4f um\n", x_true * 1e6,
              y_true * 1e6, reading.position[0] * 1e6, reading.position[1] * 1e6);
  // And the backend's calibrated readings match the plant to the ADC's resolution plus 4 sigma of noise.
  const double tol = kAiLsbPosition + 4.0e-9;
  EXPECT_NEAR(reading.position[0], x_true, tol);
  EXPECT_NEAR(reading.position[1], y_true, tol);
  EXPECT_GT(block().plant_steps.load(), 0.3 / 5.0e-5) << "the plant runs in wall time";
}

TEST_F(FakeComedi, MissingBoardIsOneMessageNamingTheDeviceFile) {
  ::setenv("FAKE_COMEDI_FAULT", "missing", 1);
  const std::string why = openError(config());
  EXPECT_NE(why.find("comedi device " + device_file_ + ": cannot open (No such device)"), std::string::npos) << why;
  ComediConfig other = config();
  other.device_file = "/dev/comedi_nothing_here";
  EXPECT_NE(openError(other).find("/dev/comedi_nothing_here: cannot open (No such file or directory)"),
            std::string::npos);
}

TEST_F(FakeComedi, WrongRangeTableIsRefusedNamingSubdeviceAndChannel) {
  ::setenv("FAKE_COMEDI_FAULT", "wrong_ranges", 1);
  const std::string why = openError(config());
  EXPECT_NE(why.find(device_file_ + ": analog-input subdevice 0 channel 0 has no voltage range covering [0, 10] V"),
            std::string::npos)
      << why;
}

TEST_F(FakeComedi, MissingSoftCalibrationIsRefusedNamingTheFile) {
  ::setenv("FAKE_COMEDI_FAULT", "no_calibration", 1);
  const std::string why = openError(config());
  EXPECT_NE(why.find("soft calibration file '/var/lib/comedi/calibrations/ni_pcimio_pci-6221_" + name_ +
                     "' cannot be read"),
            std::string::npos)
      << why;
}

TEST_F(FakeComedi, ChannelBeyondTheBoardIsRefusedNamingIt) {
  ComediConfig c = config();
  c.ao_channels = {0, 2};
  const std::string why = openError(c);
  EXPECT_NE(why.find("analog-output channel 2 does not exist (2 channels)"), std::string::npos) << why;
}

TEST_F(FakeComedi, PerChannelReadErrorOfOneChannelIsADeviceErrorAndAnUnreadablePosition) {
  ComediDevice device(config("per_channel"));
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  const DeviceReading reading = readFailingOn(device, 1);
  EXPECT_TRUE(reading.status & fault::kDeviceError);
  EXPECT_TRUE(std::isfinite(reading.position[0]));
  EXPECT_TRUE(std::isnan(reading.position[1]));
  EXPECT_EQ(device.takeIoErrorDetail(), "comedi " + device_file_ +
                                            ": comedi_data_read of analog-input subdevice 0 channel 1 failed "
                                            "(Input/output error)");
  EXPECT_EQ(device.takeIoErrorDetail(), "") << "taken once";
}

TEST_F(FakeComedi, PerChannelOneSampleWriteFailureIsStillNamedAfterTheNextGoodWrites) {
  // Every failed call latches DEVICE_ERROR; the log line that reports it comes up to 1 s later. A good write in
  // between must not erase which call and channel failed (a DEVICE_ERROR that named nothing).
  ComediDevice device(config("per_channel"));
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  writeFailingTwiceOn(device, 0, 2);
  EXPECT_EQ(device.takeIoErrorDetail(), "comedi " + device_file_ +
                                            ": comedi_data_write of analog-output subdevice 1 channel 0 failed "
                                            "(Input/output error) (2 failed calls)");
  EXPECT_EQ(device.takeIoErrorDetail(), "") << "taken once";
}

TEST_F(FakeComedi, EveryWriteBeatsTheHeartbeatAndACleanCloseMarksItClosed) {
  ComediDevice device(config());
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  ASSERT_EQ(device.heartbeatFile(), "/dev/shm/xystage_heartbeat_" + name_);
  HeartbeatMapping watch;
  ASSERT_TRUE(watch.map(device.heartbeatFile(), &why)) << why;
  EXPECT_EQ(watch.state(), HeartbeatState::kRunning);
  EXPECT_EQ(watch.pid(), ::getpid());
  const std::uint64_t before = watch.counter();
  for (int i = 0; i < 5; ++i) device.write({1.0, 1.0});
  EXPECT_EQ(watch.counter(), before + 5);
  device.close();
  EXPECT_EQ(watch.state(), HeartbeatState::kClosed);
  ::unlink(device.heartbeatFile().c_str());
}

TEST_F(FakeComedi, StuckChannelRepeatsItsLastCodeWhileTheStageMoves) {
  ComediDevice device(config());
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  const DeviceReading before = run(device, {2.0, 2.0}, 0.05);
  block().faults.stuck_channel_plus_one.store(0 + 1);
  const DeviceReading after = run(device, {8.0, 8.0}, 0.2);
  EXPECT_NEAR(after.position[0], before.position[0], 1e-15) << "X is stuck";
  EXPECT_GT(after.position[1] - before.position[1], 10e-6) << "Y moves on";
}
