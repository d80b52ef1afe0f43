// The fixture of the gtests that drive the comedi backend through the fake NI-6221 (test/fake_comedi, linked
// ahead of libcomedi): one fake device per test, its shared block as another process sees it.
#pragma once

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "fake_comedi/fake_comedi_shared.h"
#include "xystage_driver/comedi_device.h"

namespace fake_comedi_test {
constexpr double kAoLsb = 20.0 / 65535.0;  // V per code of the 6221's +-10 V output range
constexpr double kAiLsbPosition = 20.0 / 65535.0 * 5.0e-6;  // m per AI code (+-10 V range, 5 um/V)
// Calibrated output error: half a code plus the 1e-5 relative error of a 16-bit polynomial round trip.
constexpr double kCalibratedOutputTol = 0.5 * kAoLsb + 1e-5;
// The fake's uncorrected AO0 error at 5 V: -2.1 mV offset, -0.09 % gain (fake_board.cpp).
constexpr double kUncalibratedOutputError = 2.1e-3 + 0.0009 * 5.0;

// One fake device per test: its own device file name and shared block, no faults unless asked for.
using namespace xystage_driver;

class FakeComedi : public ::testing::Test {
 protected:
  void SetUp() override {
    name_ = "comedi_fake_gtest_" + std::to_string(::getpid());
    device_file_ = "/dev/" + name_;
    shm_file_ = "/dev/shm/fake_comedi_" + name_;
    ::unlink(shm_file_.c_str());
    ::setenv("FAKE_COMEDI_DEVICE", device_file_.c_str(), 1);
    ::unsetenv("FAKE_COMEDI_SHM");
    ::unsetenv("FAKE_COMEDI_FAULT");
  }
  void TearDown() override {
    if (block_) ::munmap(block_, sizeof(fake_comedi::SharedBlock));
    ::unlink(shm_file_.c_str());
  }
  ComediConfig config(const std::string& io = "insn_list") const {
    ComediConfig c;
    c.device_file = device_file_;
    c.io = io;
    return c;
  }
  // The fake's block as another process sees it (mapped after the device created it).
  fake_comedi::SharedBlock& block() {
    if (!block_) {
      const int fd = ::open(shm_file_.c_str(), O_RDWR);
      EXPECT_GE(fd, 0) << shm_file_ << " missing: is the fake libcomedi ahead of the real one?";
      void* p = ::mmap(nullptr, sizeof(fake_comedi::SharedBlock), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
      ::close(fd);
      block_ = static_cast<fake_comedi::SharedBlock*>(p);
    }
    return *block_;
  }
  // Runs the device like the loop: write then read every 50 us of wall time for `seconds`.
  DeviceReading run(ComediDevice& device, const AxisArray& volts, double seconds) {
    DeviceReading reading;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      EXPECT_TRUE(device.write(volts));
      EXPECT_TRUE(device.read(reading));
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
    return reading;
  }
  // One read with the fake failing analog-input `channel` (after a good one, so that the device had read): the
  // failed read's reading, the fault cleared again.
  DeviceReading readFailingOn(ComediDevice& device, int channel) {
    DeviceReading reading;
    EXPECT_TRUE(device.read(reading));
    block().faults.read_error_channel_plus_one.store(channel + 1);
    EXPECT_FALSE(device.read(reading));
    block().faults.read_error_channel_plus_one.store(0);
    return reading;
  }
  // Two writes with the fake failing analog-output `channel`, then `good_writes` good ones: the failed calls'
  // detail must survive the good writes until it is taken.
  void writeFailingTwiceOn(ComediDevice& device, int channel, int good_writes) {
    block().faults.write_error_channel_plus_one.store(channel + 1);
    EXPECT_FALSE(device.write({1.0, 2.0}));
    EXPECT_FALSE(device.write({1.0, 2.0}));
    block().faults.write_error_channel_plus_one.store(0);
    for (int i = 0; i < good_writes; ++i) EXPECT_TRUE(device.write({1.0, 2.0}));
  }
  std::string openError(const ComediConfig& c) {
    ComediDevice device(c);
    std::string why;
    EXPECT_FALSE(device.open(&why));
    EXPECT_FALSE(device.isOpen());
    return why;
  }

  std::string name_, device_file_, shm_file_;
  fake_comedi::SharedBlock* block_ = nullptr;
};
}  // namespace fake_comedi_test
