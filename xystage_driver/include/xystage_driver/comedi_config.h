// Parameters of the comedilib hardware backend (an NI-6221-class DAQ). Plain struct, no comedilib
// include, so that the parameter code builds even where comedilib is absent.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "xystage_driver/device.h"

namespace xystage_driver {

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
  DeviceLimits limits;
  std::array<AxisCalibration, kAxisCount> axes{};
  /// Auxiliary analog inputs sampled with the sensors (driver ~aux_inputs, copied by DriverConfig::derive()).
  std::vector<AuxInputConfig> aux_inputs;

  /// Every rule on these values. Throws xystage_params::ConfigError (a std::invalid_argument) naming the
  /// offending field(s) ("ai_aref", "axes[1].sensor_gain").
  void validate() const;
};

/// AREF_* constant for "ground", "common", "diff", "other"; throws std::invalid_argument otherwise.
int parseAnalogReference(const std::string& name);

}  // namespace xystage_driver
