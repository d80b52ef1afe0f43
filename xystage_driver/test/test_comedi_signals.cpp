// The comedi side of the auxiliary inputs, the trigger lines and the e-stop, through the fake NI-6221: aux channels
// in the sensors' list (and scan), trigger lines as one INSN_BITS in the write list with every edge recorded at its
// sample, the e-stop from a DIO line or an AI threshold, and the refusals that name what is wrong.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "fake_comedi_fixture.h"

using namespace xystage_driver;
using namespace fake_comedi_test;

namespace {
// The fake's uncorrected AI error on the +-5 V range (0.12 % gain, 1.75 mV offset) plus a code.
constexpr double kAuxVoltsTol = 1.75e-3 + 0.0012 * 5.0 + 10.0 / 65535.0;

AuxInputConfig aux(const std::string& name, int channel, int range, double scale, double offset) {
  AuxInputConfig a;
  a.name = name, a.channel = channel, a.range = range, a.scale = scale, a.offset = offset, a.unit = "V";
  return a;
}
}  // namespace

TEST_F(FakeComedi, AuxiliaryInputsAreReadInTheSensorsListAndScaled) {
  ComediConfig c = config("insn_list");
  c.aux_inputs = {aux("detector", 3, 1, 2.0, 0.1), aux("photodiode", 4, 0, -1.0, 0.0)};
  ComediDevice device(c, false);
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  EXPECT_EQ(device.callsPerRead(), 1) << "four channels, one list";
  ASSERT_EQ(device.auxInputs().size(), 2u);
  EXPECT_EQ(device.auxInputs()[0].name, "detector");
  // Given 1.25 V on AI3 and -3 V on AI4; then aux = scale * volts + offset.
  block().ai_volts[3].store(1.25);
  block().ai_volts[4].store(-3.0);
  DeviceReading reading;
  ASSERT_TRUE(device.read(reading));
  EXPECT_NEAR(reading.aux[0], 2.0 * 1.25 + 0.1, 2.0 * kAuxVoltsTol);
  EXPECT_NEAR(reading.aux[1], 3.0, 2.0 * kAuxVoltsTol);
  // The same per channel: one call each.
  ComediConfig p = c;
  p.io = "per_channel";
  ComediDevice per_channel(p, false);
  ASSERT_TRUE(per_channel.open(&why)) << why;
  EXPECT_EQ(per_channel.callsPerRead(), 4);
  ASSERT_TRUE(per_channel.read(reading));
  EXPECT_NEAR(reading.aux[0], 2.6, 2.0 * kAuxVoltsTol);
}

TEST_F(FakeComedi, TriggerLinesAreOneInstructionOfTheWriteListAndEveryEdgeIsRecorded) {
  ComediConfig c = config("insn_list");
  c.triggers.lines = {0, 1, 2, 3, 4};  // goal_active .. pixel_clock on DIO 0..4
  ComediDevice device(c, false);
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  EXPECT_EQ(block().dio_outputs.load() & 0x1fu, 0x1fu) << "the trigger lines are outputs";
  EXPECT_EQ(device.callsPerWrite(), 1) << "AO0, AO1 and the DIO word in one list";
  // Given goal active from cycle 2, a line start at cycle 5, and the pixel clock toggling from cycle 6.
  DeviceReading reading;
  for (std::uint32_t cycle = 0; cycle < 10; ++cycle) {
    std::uint32_t lines = cycle >= 2 ? trigger::kGoalActive : 0u;
    if (cycle == 5) lines |= trigger::kLineStart;
    if (cycle >= 6 && cycle % 2 == 0) lines |= trigger::kPixelClock;
    ASSERT_TRUE(device.read(reading));
    device.setTriggerOutputs(lines);
    ASSERT_TRUE(device.write({1.0, 1.0}));
  }
  // Then the fake saw each edge in its cycle: goal_active up at 2, line_start up at 5 and down at 6, pixel clock
  // up at 6 and 8, down at 7 and 9.
  const fake_comedi::SharedBlock& b = block();
  struct Expected {
    std::uint32_t line, level;
    std::uint64_t cycle;
  };
  const Expected expected[] = {{0, 1, 2}, {2, 1, 5}, {2, 0, 6}, {4, 1, 6}, {4, 0, 7}, {4, 1, 8}, {4, 0, 9}};
  ASSERT_EQ(b.edge_count.load(), std::size(expected));
  for (std::size_t i = 0; i < std::size(expected); ++i) {
    EXPECT_EQ(b.edges[i].line, expected[i].line) << "edge " << i;
    EXPECT_EQ(b.edges[i].level, expected[i].level) << "edge " << i;
    EXPECT_EQ(b.edges[i].cycle, expected[i].cycle) << "edge " << i;
    EXPECT_EQ(b.edges[i].scan, -1) << "software timing: no scan";
  }
}

TEST_F(FakeComedi, WithHardwareTimingEachEdgeCarriesTheSampleIndexOfItsScan) {
  ComediConfig c = config("insn_list");
  c.timing = "hardware";
  c.triggers.lines[2] = 6;  // line_start on DIO 6
  c.aux_inputs = {aux("detector", 5, 0, 1.0, 0.0)};
  ComediDevice device(c, false);
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  ASSERT_TRUE(device.startScans(&why)) << why;
  block().ai_volts[5].store(2.0);
  // Run the device as the hardware-timed loop does, a line start every 50 samples of the board's grid.
  std::uint64_t index = 0, starts = 0;
  std::vector<std::uint64_t> start_indices;
  DeviceReading reading;
  while (index < 1000) {
    const std::uint64_t scans = device.waitForScans();
    ASSERT_GT(scans, 0u);
    index += scans;  // the loop's index: the scan number of the newest scan (+1)
    ASSERT_TRUE(device.read(reading));
    const std::uint64_t sample = index - 1;
    const bool start = sample / 50 > starts;  // the first sample of each block of 50 that the loop ran
    if (start) starts = sample / 50, start_indices.push_back(sample);
    device.setTriggerOutputs(start ? trigger::kLineStart : 0u);
    ASSERT_TRUE(device.write({1.0, 1.0}));
  }
  EXPECT_NEAR(reading.aux[0], 2.0, 2.0 * kAuxVoltsTol) << "the aux channel is in the scan";
  // Then every rising edge of DIO 6 is recorded at the sample index of the scan its cycle ran on.
  const fake_comedi::SharedBlock& b = block();
  std::vector<std::uint64_t> rising;
  for (std::uint64_t i = 0; i < std::min<std::uint64_t>(b.edge_count.load(), fake_comedi::kEdges); ++i) {
    if (b.edges[i].line == 6 && b.edges[i].level == 1) rising.push_back(static_cast<std::uint64_t>(b.edges[i].scan));
  }
  EXPECT_EQ(rising, start_indices);
}

TEST_F(FakeComedi, TheEStopIsADioLineOrAnAnalogThresholdReadEveryCycle) {
  ComediConfig digital = config("insn_list");
  digital.estop.source = "digital";
  digital.estop.channel = 7;
  digital.estop.active_low = true;
  ComediDevice device(digital, false);
  std::string why;
  ASSERT_TRUE(device.open(&why)) << why;
  EXPECT_EQ(device.callsPerRead(), 1) << "the e-stop line joins the read list";
  EXPECT_FALSE(block().dio_outputs.load() & (1u << 7)) << "the e-stop line is an input";
  DeviceReading reading;
  block().dio_state.store(1u << 7);  // the loop closed: high
  ASSERT_TRUE(device.read(reading));
  EXPECT_FALSE(reading.estop);
  block().dio_state.store(0);  // pressed (or the wire cut): low
  ASSERT_TRUE(device.read(reading));
  EXPECT_TRUE(reading.estop);
  ComediConfig analog = config("per_channel");
  analog.estop.source = "analog";
  analog.estop.channel = 9;
  analog.estop.active_low = false;
  analog.estop.threshold = 2.5;
  ComediDevice analog_device(analog, false);
  ASSERT_TRUE(analog_device.open(&why)) << why;
  block().ai_volts[9].store(1.0);
  ASSERT_TRUE(analog_device.read(reading));
  EXPECT_FALSE(reading.estop);
  block().ai_volts[9].store(4.0);
  ASSERT_TRUE(analog_device.read(reading));
  EXPECT_TRUE(reading.estop);
}

TEST_F(FakeComedi, SignalsTheBoardCannotCarryAreRefusedNamingThem) {
  ComediConfig c = config();
  c.aux_inputs = {aux("detector", 16, 0, 1.0, 0.0)};
  EXPECT_NE(openError(c).find("auxiliary input 'detector': analog-input channel 16 does not exist (16 channels)"),
            std::string::npos);
  c = config();
  c.aux_inputs = {aux("detector", 3, 7, 1.0, 0.0)};
  EXPECT_NE(openError(c).find("auxiliary input 'detector': analog-input channel 3 has no voltage range 7"),
            std::string::npos);
  c = config();
  c.triggers.subdevice = 0;
  c.triggers.lines[0] = 1;
  EXPECT_NE(openError(c).find("triggers: subdevice 0 is not a digital-I/O subdevice"), std::string::npos);
  auto refused = [](const ComediConfig& bad) {
    try {
      bad.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  c = config();
  c.estop.source = "maybe";
  EXPECT_NE(refused(c).find("estop.source"), std::string::npos);
  c = config();
  c.triggers.lines[2] = 40;
  EXPECT_NE(refused(c).find("triggers.lines[2]"), std::string::npos);
  c = config();
  c.triggers.lines = {1, 1, -1, -1, -1};
  EXPECT_NE(refused(c).find("two trigger lines on DIO line 1"), std::string::npos);
  c = config();
  c.aux_inputs = {aux("a", 2, 0, 1, 0), aux("b", 3, 0, 1, 0), aux("c", 4, 0, 1, 0), aux("d", 5, 0, 1, 0),
                  aux("e", 6, 0, 1, 0)};
  EXPECT_NE(refused(c).find("aux_inputs"), std::string::npos);
  c = config();
  c.aux_inputs = {aux("x again", 0, 0, 1, 0)};
  EXPECT_NE(refused(c).find("aux_inputs[0].channel"), std::string::npos);
}
