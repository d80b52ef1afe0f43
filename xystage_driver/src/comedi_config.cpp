#include "xystage_driver/comedi_config.h"

#include <cmath>
#include <stdexcept>

namespace xystage_driver {

int parseAnalogReference(const std::string& name) {
  // Values of comedilib's AREF_GROUND, AREF_COMMON, AREF_DIFF, AREF_OTHER (comedi.h).
  if (name == "ground") return 0;
  if (name == "common") return 1;
  if (name == "diff") return 2;
  if (name == "other") return 3;
  throw std::invalid_argument("analog reference must be 'ground', 'common', 'diff' or 'other', got '" + name + "'");
}

void ComediConfig::validate() const {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("comedi: " + what);
  };
  require(!device_file.empty(), "device_file must not be empty");
  require(ai_subdevice >= -1 && ao_subdevice >= -1, "ai_subdevice/ao_subdevice must be >= 0 or -1 (auto)");
  require(ai_range >= -1 && ao_range >= -1, "ai_range/ao_range must be >= 0 or -1 (auto)");
  for (int a = 0; a < kAxisCount; ++a) {
    require(ai_channels[a] >= 0 && ao_channels[a] >= 0, "channels must be >= 0");
    require(axes[a].sensor_gain != 0.0 && std::isfinite(axes[a].sensor_gain), "calibration sensor_gain must be finite and non-zero");
    require(axes[a].output_gain != 0.0 && std::isfinite(axes[a].output_gain), "calibration output_gain must be finite and non-zero");
    require(limits.voltage_max[a] > limits.voltage_min[a], "voltage_max must exceed voltage_min");
  }
  require(ai_channels[0] != ai_channels[1], "ai_channels must differ for X and Y");
  require(ao_channels[0] != ao_channels[1], "ao_channels must differ for X and Y");
  require(ai_max > ai_min, "ai_max must exceed ai_min");
  require(calibration == "auto" || calibration == "softcal" || calibration == "hardcal" || calibration == "none",
          "calibration must be 'auto', 'softcal', 'hardcal' or 'none', got '" + calibration + "'");
  try {
    parseAnalogReference(ai_aref);
    parseAnalogReference(ao_aref);
  } catch (const std::invalid_argument& e) {
    require(false, std::string("ai_aref/ao_aref: ") + e.what());
  }
}

}  // namespace xystage_driver
