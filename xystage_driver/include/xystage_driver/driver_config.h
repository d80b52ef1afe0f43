// Everything the driver nodelet is configured with (config/driver.yaml, simulator.yaml, plant.yaml,
// stage.yaml), as one ROS-free struct whose validate() holds every rule that is not already a rule of one
// of its parts (LoopConfig, SimulatorConfig, ComediConfig, DeviceLimits, AxisCalibration).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "xystage_driver/aux_inputs.h"
#include "xystage_driver/comedi_config.h"
#include "xystage_driver/device.h"
#include "xystage_driver/loop_config.h"
#include "xystage_driver/master_watch.h"
#include "xystage_driver/simulated_stage.h"

namespace xystage_driver {

/// What the driver publishes and how often (loop time unless said otherwise).
struct PublishRates {
  double state_rate = 200.0;              ///< Hz, StageState
  double joint_state_rate = 100.0;        ///< Hz, JointState (0 = off)
  std::uint32_t samples_per_block = 200;  ///< samples per SampleBlock (every sample is published)
  double clock_period = 1.0e-2;           ///< s of sim time between /clock messages (lockstep)
  double diagnostic_period = 1.0;         ///< s, wall clock
};

/// What the driver exposes beyond the controller's action (docs/security.md), and what it does when the
/// controller goes away.
struct ExposureConfig {
  bool open_loop_enabled = false;               ///< follow voltage_command (only while no law is attached)
  bool fault_injection_enabled = false;         ///< advertise ~inject_fault (simulator only)
  std::string controller_loss_action = "hold";  ///< hold | ramp (to stop/rest_voltage over stop/ramp_time)
  double controller_loss_shutdown_after = 5.0;  ///< s (wall) after a controller loss until the stack stops (0 = never)
};

/// Lockstep only: how far the loop may run ahead of the recorder (RecordingGate); key lockstep_recorder/.
struct RecorderFollowing {
  double max_lead = 10.0;      ///< s of loop time past the recorder's written_end (0 = do not follow it)
  double stall_timeout = 5.0;  ///< s (wall) without the recorder's progress after which the loop runs on
};

struct DriverConfig {
  std::string backend = "simulator";  ///< simulator | comedi
  DeviceLimits stage;                 ///< config/stage.yaml
  std::string frame_id = "xystage_base";
  std::array<AxisCalibration, kAxisCount> calibration{};
  double position_margin = 2.0e-6;  ///< m beyond the travel at which a reading is a sensor fault
  LoopConfig loop;                  ///< safety limits derived from stage and position_margin by derive()
  SimulatorConfig simulator;        ///< used when backend is simulator
  ComediConfig comedi;              ///< used when backend is comedi
  PublishRates publish;
  bool lockstep_start_on_subscriber = false;
  RecorderFollowing recorder_gate;
  ExposureConfig exposure;
  MasterLossConfig master_loss;  ///< what to do when the ROS master goes away (~master_loss)
  std::vector<AuxInputParams> aux_inputs;  ///< auxiliary analog inputs (~aux_inputs); none by default

  /// Copies the shared values into the parts: stage limits and calibration into the loop's safety layer
  /// (position range = travel +- position_margin), the simulator and the comedi backend; the loop's sample
  /// period into the simulator; the aux inputs into both backends.
  void derive();
  /// Throws xystage_params::ConfigError naming the field(s), prefixed by the part ("loop.spin_margin").
  void validate() const;
};

/// Publisher decimations (samples) of a rate (Hz) at the loop's period: at least 1.
std::uint32_t decimation(double rate, double sample_period);

}  // namespace xystage_driver
