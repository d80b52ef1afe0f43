// Parameters of the comedilib hardware backend (an NI-6221-class DAQ). Plain struct, no comedilib
// include, so that the parameter code builds even where comedilib is absent.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "xystage_driver/device.h"

namespace xystage_driver {

/// The trigger:: lines on the board's digital outputs (comedi/triggers): the DIO line of each logical line, -1 = not
/// wired. The wired lines are configured as outputs at open and written in the cycle's write list (INSN_BITS).
struct ComediTriggerConfig {
  int subdevice = -1;                                    ///< -1: the first digital-I/O subdevice
  std::array<int, trigger::kLineCount> lines{-1, -1, -1, -1, -1};  ///< goal_active, in_position, line_start,
                                                                   ///< frame_start, pixel_clock
  bool any() const {
    for (int l : lines) {
      if (l >= 0) return true;
    }
    return false;
  }
};

/// The e-stop input (comedi/estop), read every cycle into DeviceReading::estop.
struct ComediEStopConfig {
  std::string source = "none";  ///< none | digital (a DIO line) | analog (an AI channel against a threshold)
  int subdevice = -1;           ///< -1: the first digital-I/O (digital) or the analog-input subdevice (analog)
  int channel = 0;              ///< DIO line or AI channel
  bool active_low = true;       ///< digital: asserted at 0 (a broken wire stops); analog: asserted below threshold
  double threshold = 2.5;       ///< V, analog: asserted at or above it (at or below with active_low)
};

struct ComediConfig {
  std::string device_file = "/dev/comedi0";
  int ai_subdevice = -1;                          ///< -1: the first analog-input subdevice
  int ao_subdevice = -1;                          ///< -1: the first analog-output subdevice
  std::array<int, kAxisCount> ai_channels{0, 1};  ///< sensor inputs (E-509 outputs), X and Y
  std::array<int, kAxisCount> ao_channels{0, 1};  ///< amplifier inputs (E-503), X and Y
  int ai_range = -1;                              ///< comedi range index; -1: narrowest covering [ai_min, ai_max]
  int ao_range = -1;                              ///< -1: narrowest covering the stage's voltage limits
  double ai_min = 0.0;                            ///< V, sensor output span the input range must cover
  double ai_max = 10.0;                           ///< V
  std::string ai_aref = "diff";                   ///< ground | common | diff | other
  std::string ao_aref = "ground";
  std::string calibration = "auto";  ///< auto | softcal | hardcal | none
  std::string calibration_file;      ///< softcal file; empty: comedilib's default path for the device
  /// How a cycle talks to the board: "insn_list" (the reads in one comedi_do_insnlist, the writes in another: two
  /// ioctls per cycle, whatever the channel count) or "per_channel" (one comedi_data_read/write per channel).
  std::string io = "insn_list";
  /// When the inputs are sampled: "software" (each cycle's read, the loop paced by the OS clock) or "hardware" (an
  /// analog-input command: the board's scan clock at the loop rate samples them and paces the loop).
  std::string timing = "software";
  double sample_period = 5e-5;  ///< s, the loop's (driver ~sample_period): the scan clock of hardware timing
  /// Auxiliary analog inputs (driver ~aux_inputs, copied by DriverConfig::derive()), sampled in the same list or
  /// scan as the sensors, on the AI subdevice with ai_aref; at most kAuxInputCount.
  std::vector<AuxInputConfig> aux_inputs;
  ComediTriggerConfig triggers;
  ComediEStopConfig estop;
  DeviceLimits limits;
  std::array<AxisCalibration, kAxisCount> axes{};

  /// Every rule on these values. Throws xystage_params::ConfigError (a std::invalid_argument) naming the
  /// offending field(s) ("ai_aref", "axes[1].sensor_gain").
  void validate() const;
};

/// AREF_* constant for "ground", "common", "diff", "other"; throws std::invalid_argument otherwise.
int parseAnalogReference(const std::string& name);

}  // namespace xystage_driver
