// Every rule of the driver's config structs, ROS-free: the shipped defaults pass, and each broken value
// is refused with a ConfigError whose fields name exactly what is wrong (the loader turns those fields
// into the user's keys and files; see xystage_params' tests for that half).
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_driver/driver_config.h"
#include "xystage_params/config_error.h"

using namespace xystage_driver;
using xystage_params::ConfigError;

namespace {
using Fields = std::vector<std::string>;

DriverConfig shipped() {
  DriverConfig c;
  c.loop.stop_ramp_time = 0.5;
  c.derive();
  return c;
}

/// The fields of the ConfigError that `change` provokes (empty when accepted).
Fields refusal(const std::function<void(DriverConfig&)>& change) {
  DriverConfig c = shipped();
  change(c);
  c.derive();
  try {
    c.validate();
  } catch (const ConfigError& e) {
    return e.fields();
  }
  return {};
}
}  // namespace

TEST(DriverConfig, ShippedDefaultsAreAccepted) {
  EXPECT_EQ(refusal([](DriverConfig&) {}), Fields{});
  EXPECT_EQ(refusal([](DriverConfig& c) {
              c.backend = "comedi";
              c.loop.pacing = Pacing::kRealtime;
            }),
            Fields{});
}

TEST(DriverConfig, EachLoopRuleNamesItsField) {
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.sample_period = 0.0; }), Fields{"loop.sample_period"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.sample_period = 2.0; }), Fields{"loop.sample_period"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.lockstep_max_speed = -1.0; }), Fields{"loop.lockstep_max_speed"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.ring_capacity = 1; }), Fields{"loop.ring_capacity"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.priority = 500; }), Fields{"loop.priority"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.cpu = -2; }), Fields{"loop.cpu"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.safety.slew_rate = -1.0; }), Fields{"loop.safety.slew_rate"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.safety.controller_timeout = -1.0; }),
            Fields{"loop.safety.controller_timeout"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.stop_ramp_time = -0.5; }), Fields{"loop.stop_ramp_time"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.initial_voltage[0] = 20.0; }),
            (Fields{"loop.initial_voltage[0]", "loop.safety.voltage_max[0]"}));
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.rest_voltage[1] = -1.0; }),
            (Fields{"loop.rest_voltage[1]", "loop.safety.voltage_min[1]"}));
}

TEST(DriverConfig, CrossConstraintsNameBothFields) {
  // A sample period of 1 us under the shipped 30 us spin margin: both fields, so the changed one is named.
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.sample_period = 1e-6; }),
            (Fields{"loop.spin_margin", "loop.sample_period"}));
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.spin_margin = 1e-4; }),
            (Fields{"loop.spin_margin", "loop.sample_period"}));
  // 10 V at 2e4 V/s takes 0.5 ms: a 10 us ramp is cut short by the slew limit.
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.stop_ramp_time = 1e-5; }),
            (Fields{"loop.stop_ramp_time", "loop.safety.slew_rate"}));
  EXPECT_EQ(refusal([](DriverConfig& c) { c.loop.stop_ramp_time = 5e-4; }), Fields{}) << "exactly the slew time";
  EXPECT_EQ(refusal([](DriverConfig& c) { c.backend = "comedi"; }), (Fields{"loop.pacing", "backend"}));
  EXPECT_EQ(refusal([](DriverConfig& c) { c.publish.state_rate = 30000.0; }),
            (Fields{"publish.state_rate", "loop.sample_period"}));
  EXPECT_EQ(refusal([](DriverConfig& c) { c.publish.clock_period = 1e-5; }),
            (Fields{"publish.clock_period", "loop.sample_period"}));
}

TEST(DriverConfig, StageCalibrationAndPublishRulesNameTheirFields) {
  EXPECT_EQ(refusal([](DriverConfig& c) { c.backend = "banana"; }), Fields{"backend"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.stage.voltage_max[1] = -1.0; }),
            (Fields{"stage.voltage_max[1]", "stage.voltage_min[1]"}));
  EXPECT_EQ(refusal([](DriverConfig& c) { c.stage.travel_max[0] = 0.0; }),
            (Fields{"stage.travel_max[0]", "stage.travel_min[0]"}));
  EXPECT_EQ(refusal([](DriverConfig& c) { c.calibration[1].sensor_gain = 0.0; }), Fields{"calibration[1].sensor_gain"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.calibration[0].output_gain = 0.0; }), Fields{"calibration[0].output_gain"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.position_margin = -1e-6; }), Fields{"position_margin"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.publish.state_rate = -200.0; }),
            (Fields{"publish.state_rate", "loop.sample_period"}));
  EXPECT_EQ(refusal([](DriverConfig& c) { c.publish.samples_per_block = 0; }), Fields{"publish.samples_per_block"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.publish.diagnostic_period = 0.0; }), Fields{"publish.diagnostic_period"});
}

TEST(DriverConfig, EachSimulatorRuleNamesItsField) {
  EXPECT_EQ(refusal([](DriverConfig& c) { c.simulator.mismatch.dc_gain = 0.5; }), Fields{"simulator.mismatch.dc_gain"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.simulator.cross_coupling.xy_db = 0.0; }),
            Fields{"simulator.cross_coupling.xy_db"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.simulator.hysteresis.loop_width = 0.4; }),
            Fields{"simulator.hysteresis.loop_width"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.simulator.hysteresis.operators = 0; }),
            Fields{"simulator.hysteresis.operators"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.simulator.creep.tau_min = 0.0; }), Fields{"simulator.creep.tau_min"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.simulator.creep.tau_max = 1e6; }),
            (Fields{"simulator.creep.tau_max", "simulator.creep.tau_min"}));
  EXPECT_EQ(refusal([](DriverConfig& c) { c.simulator.noise.position_rms = -1e-9; }),
            Fields{"simulator.noise.position_rms"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.simulator.quantisation.dac_bits = 64; }),
            Fields{"simulator.quantisation.dac_bits"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.simulator.quantisation.adc_max = -1.0; }),
            (Fields{"simulator.quantisation.adc_max", "simulator.quantisation.adc_min"}));
  // The comedi part is checked only for the comedi backend.
  EXPECT_EQ(refusal([](DriverConfig& c) { c.comedi.ai_aref = "sideways"; }), Fields{});
}

TEST(DriverConfig, EachComediRuleNamesItsField) {
  auto comedi = [](std::function<void(ComediConfig&)> f) {
    return refusal([&](DriverConfig& c) {
      c.backend = "comedi";
      c.loop.pacing = Pacing::kRealtime;
      f(c.comedi);
    });
  };
  EXPECT_EQ(comedi([](ComediConfig& c) { c.device_file = ""; }), Fields{"comedi.device_file"});
  EXPECT_EQ(comedi([](ComediConfig& c) { c.ai_channels = {0, 0}; }), Fields{"comedi.ai_channels"});
  EXPECT_EQ(comedi([](ComediConfig& c) { c.ao_channels[1] = -1; }), Fields{"comedi.ao_channels[1]"});
  EXPECT_EQ(comedi([](ComediConfig& c) { c.ai_max = -1.0; }), (Fields{"comedi.ai_max", "comedi.ai_min"}));
  EXPECT_EQ(comedi([](ComediConfig& c) { c.ai_aref = "sideways"; }), Fields{"comedi.ai_aref"});
  EXPECT_EQ(comedi([](ComediConfig& c) { c.calibration = "sometimes"; }), Fields{"comedi.calibration"});
  EXPECT_EQ(comedi([](ComediConfig& c) { c.io = "batched"; }), Fields{"comedi.io"});
  EXPECT_EQ(comedi([](ComediConfig& c) { c.timing = "sometimes"; }), Fields{"comedi.timing"});
  EXPECT_EQ(comedi([](ComediConfig& c) { c.timing = "hardware"; }), Fields{}) << "hardware timing in realtime";
  // Hardware timing keeps the board's scan grid: a contiguous index, or lockstep, is refused naming both fields.
  EXPECT_EQ(refusal([](DriverConfig& c) {
              c.backend = "comedi";
              c.comedi.timing = "hardware";
              c.loop.pacing = Pacing::kRealtime;
              c.loop.on_missed_deadline = MissedDeadlinePolicy::kContiguous;
            }),
            (Fields{"comedi.timing", "loop.on_missed_deadline"}));
  EXPECT_EQ(refusal([](DriverConfig& c) {
              c.backend = "comedi";
              c.comedi.timing = "hardware";
              c.loop.pacing = Pacing::kLockstep;
            }),
            (Fields{"comedi.timing", "loop.pacing"}));
}

TEST(DriverConfig, DeriveCopiesTheStageIntoTheSafetyLayerWithTheMargin) {
  const DriverConfig c = shipped();
  constexpr double kTol = 1e-15;
  EXPECT_NEAR(c.loop.safety.position_max[0], 41e-6 + 2e-6, kTol);
  EXPECT_NEAR(c.loop.safety.position_min[1], -2e-6, kTol);
  EXPECT_NEAR(c.loop.safety.voltage_max[1], 10.0, kTol);
  EXPECT_NEAR(c.simulator.sample_period, 5e-5, kTol);
  EXPECT_EQ(decimation(200.0, 5e-5), 100u);
  EXPECT_EQ(decimation(0.0, 5e-5), 0u);
  EXPECT_EQ(decimation(1e6, 5e-5), 1u);
}

TEST(DriverConfig, ExposureRulesNameTheirFieldAndDefaultsExposeNothing) {
  // Given the shipped defaults: no open-loop commands, no fault injection (docs/security.md).
  const DriverConfig defaults;
  EXPECT_FALSE(defaults.exposure.open_loop_enabled);
  EXPECT_FALSE(defaults.exposure.fault_injection_enabled);
  EXPECT_EQ(defaults.exposure.controller_loss_action, "hold");
  // When a loss action or a shutdown delay is malformed, then the refusal names exactly that field.
  EXPECT_EQ(refusal([](DriverConfig& c) { c.exposure.controller_loss_action = "explode"; }),
            Fields{"exposure.controller_loss_action"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.exposure.controller_loss_shutdown_after = -1.0; }),
            Fields{"exposure.controller_loss_shutdown_after"});
  EXPECT_EQ(refusal([](DriverConfig& c) { c.exposure.controller_loss_action = "ramp"; }), Fields{});
}
