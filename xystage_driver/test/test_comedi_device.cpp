// Tier-1 tests of the comedi backend without hardware: range choice, comedilib conversions, the axis
// scaling, configuration checks and a missing device file.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_driver/comedi_device.h"
#include "xystage_driver/device_factory.h"

using namespace xystage_driver;

namespace {
// The NI-6221's analog-input ranges (comedi ni_pcimio driver, M-series 622x): +-10, +-5, +-1, +-0.2 V.
std::vector<comedi_range> ni6221InputRanges() {
  return {{-10.0, 10.0, UNIT_volt}, {-5.0, 5.0, UNIT_volt}, {-1.0, 1.0, UNIT_volt}, {-0.2, 0.2, UNIT_volt}};
}
constexpr lsampl_t kMax16 = 65535;
}  // namespace

TEST(ComediRange, PicksTheNarrowestVoltageRangeCoveringTheSpan) {
  const auto ranges = ni6221InputRanges();
  EXPECT_EQ(chooseComediRange(ranges, 0.0, 10.0), 0);  // the sensors' 0..10 V needs +-10 V
  EXPECT_EQ(chooseComediRange(ranges, 0.0, 4.0), 1);
  EXPECT_EQ(chooseComediRange(ranges, -0.1, 0.15), 3);
  EXPECT_EQ(chooseComediRange(ranges, 0.0, 12.0), -1);
  std::vector<comedi_range> with_unipolar = ranges;
  with_unipolar.push_back({0.0, 10.0, UNIT_volt});
  with_unipolar.push_back({0.0, 5.0, UNIT_mA});  // not volts: never chosen
  EXPECT_EQ(chooseComediRange(with_unipolar, 0.0, 10.0), 4);
  EXPECT_EQ(chooseComediRange(with_unipolar, 0.0, 4.0), 1);
}

TEST(ComediConverter, NominalConversionIsTheRangesLinearMap) {
  // comedi_to_phys: v = min + (max - min) raw / maxdata; 16 bits over +-10 V: 305.2 uV per code.
  const ComediChannelConverter c(comedi_range{-10.0, 10.0, UNIT_volt}, kMax16);
  EXPECT_FALSE(c.calibrated());
  for (lsampl_t raw : {1u, 1000u, 32768u, 49151u, 65534u}) {
    EXPECT_NEAR(c.toVolts(raw), -10.0 + 20.0 * raw / 65535.0, 1e-9) << raw;
  }
  EXPECT_EQ(c.fromVolts(5.0), 49151u);   // round(15 / 20 * 65535) = round(49151.25)
  EXPECT_EQ(c.fromVolts(0.0), 32768u);   // round(32767.5)
  EXPECT_EQ(c.fromVolts(12.0), kMax16);  // clamped to the range
  EXPECT_EQ(c.fromVolts(-12.0), 0u);
  EXPECT_EQ(c.fromVolts(NAN), 0u);
  // Round trip within half a code.
  for (double v : {0.0, 1.234, 5.0, 9.999}) EXPECT_NEAR(c.toVolts(c.fromVolts(v)), v, 0.5 * 20.0 / 65535.0 + 1e-12);
}

TEST(ComediConverter, CalibratedConversionUsesThePolynomials) {
  // A softcal-style first-order polynomial with a 1 mV offset and a 0.1 % gain error around the mid code.
  comedi_polynomial_t to{}, from{};
  to.order = 1;
  to.expansion_origin = 32767.5;
  to.coefficients[0] = 0.001;
  to.coefficients[1] = 20.0 / 65535.0 * 0.999;
  from.order = 1;
  from.expansion_origin = 0.001;
  from.coefficients[0] = 32767.5;
  from.coefficients[1] = 1.0 / to.coefficients[1];
  const ComediChannelConverter c(comedi_range{-10.0, 10.0, UNIT_volt}, kMax16, to, from);
  EXPECT_TRUE(c.calibrated());
  EXPECT_NEAR(c.toVolts(40000), 0.001 + (40000 - 32767.5) * 20.0 / 65535.0 * 0.999, 1e-9);
  const lsampl_t code = c.fromVolts(3.0);
  EXPECT_NEAR(static_cast<double>(code), 32767.5 + (3.0 - 0.001) / (20.0 / 65535.0 * 0.999), 0.5 + 1e-9);
  EXPECT_NEAR(c.toVolts(code), 3.0, 20.0 / 65535.0);
  EXPECT_EQ(c.fromVolts(10.0), kMax16);  // the polynomial maps +10 V past the last code: clamped
  EXPECT_EQ(c.fromVolts(-10.0), 0u);
}

TEST(ComediScaling, AppliesCalibrationAndClampsOutputsToTheStageRange) {
  AxisCalibration cal;
  cal.sensor_gain = 5.0e-6;  // m/V: 0..10 V is -5..45 um
  cal.sensor_offset = -5.0e-6;
  cal.output_gain = 1.0;
  cal.output_offset = 0.05;
  const ComediAxisScaling s(cal, 0.0, 10.0);
  EXPECT_NEAR(s.position(0.0), -5.0e-6, 1e-15);
  EXPECT_NEAR(s.position(5.0), 20.0e-6, 1e-15);
  EXPECT_NEAR(s.outputVolts(3.0), 3.05, 1e-12);
  EXPECT_NEAR(s.outputVolts(11.0), 10.0, 1e-12);
  EXPECT_NEAR(s.outputVolts(-1.0), 0.0, 1e-12);
  EXPECT_NEAR(s.outputVolts(NAN), 0.0, 1e-12);
}

TEST(ComediConfig, RejectsBadParametersNamingThem) {
  ComediConfig c;
  EXPECT_NO_THROW(c.validate());
  auto message = [](ComediConfig bad) {
    try {
      bad.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  ComediConfig bad = c;
  bad.ai_aref = "floating";
  EXPECT_NE(message(bad).find("aref"), std::string::npos);
  bad = c;
  bad.ao_channels = {1, 1};
  EXPECT_NE(message(bad).find("ao_channels"), std::string::npos);
  bad = c;
  bad.calibration = "magic";
  EXPECT_NE(message(bad).find("calibration"), std::string::npos);
  bad = c;
  bad.io = "batched";
  EXPECT_NE(message(bad).find("io: must be 'insn_list' or 'per_channel', got 'batched'"), std::string::npos)
      << message(bad);
  bad = c;
  bad.device_file = "";
  EXPECT_NE(message(bad).find("device_file"), std::string::npos);
  // Our numeric analog references are comedilib's.
  EXPECT_EQ(parseAnalogReference("ground"), AREF_GROUND);
  EXPECT_EQ(parseAnalogReference("common"), AREF_COMMON);
  EXPECT_EQ(parseAnalogReference("diff"), AREF_DIFF);
  EXPECT_EQ(parseAnalogReference("other"), AREF_OTHER);
}

TEST(ComediDevice, MissingDeviceFileGivesOneClearErrorAndNoCrash) {
  ComediConfig c;
  c.device_file = "/dev/comedi_does_not_exist7";
  DeviceParameters p;
  p.backend = "comedi";
  p.comedi = c;
  std::string why;
  std::unique_ptr<Device> device = makeDevice(p, &why);
  ASSERT_NE(device, nullptr) << why;
  EXPECT_FALSE(device->open(&why));
  EXPECT_NE(why.find("/dev/comedi_does_not_exist7"), std::string::npos) << why;
  EXPECT_FALSE(device->isOpen());
  DeviceReading reading;
  EXPECT_FALSE(device->read(reading));
  EXPECT_TRUE(reading.status & fault::kDeviceError);
  EXPECT_FALSE(device->write({1.0, 1.0}));
  std::string inject_why;
  EXPECT_FALSE(device->injectFault({FaultKind::kSensorNan, 0, 0.0, 0}, &inject_why))
      << "hardware refuses fault injection";
}
