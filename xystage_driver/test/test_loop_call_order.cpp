// Tier-2 test of the loop (its LoopCore, stepped on the test thread) against a strict mock device: the loop
// calls exactly read() then write() once per cycle, writes the safety layer's output, and stops calling the
// device once stopped.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "xystage_driver/testing/stepped_loop.h"

using namespace xystage_driver;
using ::testing::_;
using ::testing::DoAll;
using ::testing::InSequence;
using ::testing::Return;
using ::testing::SetArgReferee;
using ::testing::StrictMock;

namespace {
class MockDevice : public Device {
 public:
  MOCK_METHOD(bool, open, (std::string*), (override));
  MOCK_METHOD(void, close, (), (noexcept, override));
  MOCK_METHOD(bool, isOpen, (), (const, noexcept, override));
  MOCK_METHOD(std::string, description, (), (const, override));
  MOCK_METHOD(const DeviceLimits&, limits, (), (const, noexcept, override));
  MOCK_METHOD(const AxisCalibration&, calibration, (int), (const, noexcept, override));
  MOCK_METHOD(bool, read, (DeviceReading&), (noexcept, override));
  MOCK_METHOD(bool, write, (const AxisArray&), (noexcept, override));
};

DeviceReading at(double x, double y) {
  DeviceReading r;
  r.position = {x, y};
  return r;
}
}  // namespace

TEST(LoopCallOrder, ReadThenWriteOncePerCycleAndNothingAfterStop) {
  StrictMock<MockDevice> device;
  LoopConfig config;
  config.initial_voltage = {2.0, 3.0};
  EXPECT_CALL(device, isOpen()).WillRepeatedly(Return(true));
  SteppedLoop loop(device, config);
  {
    InSequence order;
    for (int k = 0; k < 3; ++k) {
      EXPECT_CALL(device, read(_)).WillOnce(DoAll(SetArgReferee<0>(at(7e-6, 11e-6)), Return(true)));
      EXPECT_CALL(device, write(AxisArray{2.0, 3.0})).WillOnce(Return(true));
    }
    // A device error on write latches the safe state; the loop keeps holding the last command.
    EXPECT_CALL(device, read(_)).WillOnce(DoAll(SetArgReferee<0>(at(7e-6, 11e-6)), Return(true)));
    EXPECT_CALL(device, write(AxisArray{2.0, 3.0})).WillOnce(Return(false));
    EXPECT_CALL(device, read(_)).WillOnce(DoAll(SetArgReferee<0>(at(7e-6, 11e-6)), Return(true)));
    EXPECT_CALL(device, write(AxisArray{2.0, 3.0})).WillOnce(Return(true));
  }
  ASSERT_TRUE(loop.start(nullptr));
  loop.runSamples(4);
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kDeviceError);
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kSafeState);
  loop.runSamples(1);
  loop.stop();
  EXPECT_EQ(loop.runSamples(5), 0u) << "a stopped loop runs no cycle";
}

TEST(LoopCallOrder, ReadFailureIsADeviceErrorFault) {
  StrictMock<MockDevice> device;
  LoopConfig config;
  EXPECT_CALL(device, isOpen()).WillRepeatedly(Return(true));
  SteppedLoop loop(device, config);
  {
    InSequence order;
    EXPECT_CALL(device, read(_)).WillOnce(Return(false));
    EXPECT_CALL(device, write(_)).WillOnce(Return(true));
    EXPECT_CALL(device, read(_)).WillOnce(DoAll(SetArgReferee<0>(at(1e-6, 1e-6)), Return(true)));
    EXPECT_CALL(device, write(_)).WillOnce(Return(true));
  }
  ASSERT_TRUE(loop.start(nullptr));
  loop.runSamples(1);
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kDeviceError);
  std::string why;
  std::uint32_t cleared = 0;
  EXPECT_FALSE(loop.resetFault(&why, &cleared)) << "the failing read is the latest one";
  EXPECT_NE(why.find("device error"), std::string::npos) << why;
  loop.runSamples(1);  // a good read
  EXPECT_TRUE(loop.resetFault(&why, &cleared)) << why;
  EXPECT_TRUE(cleared & fault::kDeviceError);
}
