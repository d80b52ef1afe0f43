#include "xystage_driver/comedi_config.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "xystage_driver/aux_inputs.h"
#include "xystage_params/config_error.h"

namespace xystage_driver {

using xystage_params::element;
using xystage_params::nested;
using xystage_params::require;
using xystage_params::requireRelated;

int parseAnalogReference(const std::string& name) {
  // Values of comedilib's AREF_GROUND, AREF_COMMON, AREF_DIFF, AREF_OTHER (comedi.h).
  if (name == "ground") return 0;
  if (name == "common") return 1;
  if (name == "diff") return 2;
  if (name == "other") return 3;
  throw std::invalid_argument("analog reference must be 'ground', 'common', 'diff' or 'other', got '" + name + "'");
}

void ComediConfig::validate() const {
  require(!device_file.empty(), "device_file", "must not be empty");
  require(ai_subdevice >= -1, "ai_subdevice", "must be >= 0 or -1 (auto)");
  require(ao_subdevice >= -1, "ao_subdevice", "must be >= 0 or -1 (auto)");
  require(ai_range >= -1, "ai_range", "must be >= 0 or -1 (auto)");
  require(ao_range >= -1, "ao_range", "must be >= 0 or -1 (auto)");
  for (int a = 0; a < kAxisCount; ++a) {
    require(ai_channels[a] >= 0, element("ai_channels", a), "must be >= 0");
    require(ao_channels[a] >= 0, element("ao_channels", a), "must be >= 0");
    nested(element("axes", a) + ".", [&] { axes[a].validate(); });
  }
  nested("limits.", [&] { limits.validate(); });
  require(ai_channels[0] != ai_channels[1], "ai_channels", "must differ for X and Y");
  require(ao_channels[0] != ao_channels[1], "ao_channels", "must differ for X and Y");
  requireRelated(ai_max > ai_min, {"ai_max", "ai_min"}, "ai_max must exceed ai_min (V)");
  require(calibration == "auto" || calibration == "softcal" || calibration == "hardcal" || calibration == "none",
          "calibration", "must be 'auto', 'softcal', 'hardcal' or 'none', got '" + calibration + "'");
  require(io == "insn_list" || io == "per_channel", "io", "must be 'insn_list' or 'per_channel', got '" + io + "'");
  require(triggers.subdevice >= -1, "triggers.subdevice", "must be >= 0 or -1 (the first digital-I/O subdevice)");
  for (int l = 0; l < trigger::kLineCount; ++l) {
    const int line = triggers.lines[l];
    require(line >= -1 && line < 32, element("triggers.lines", l), "must be a DIO line 0..31, or -1 (not wired)");
    for (int m = 0; m < l; ++m) {
      require(line < 0 || triggers.lines[m] != line, "triggers.lines",
              "two trigger lines on DIO line " + std::to_string(line));
    }
  }
  require(estop.source == "none" || estop.source == "digital" || estop.source == "analog", "estop.source",
          "must be 'none', 'digital' or 'analog', got '" + estop.source + "'");
  require(estop.subdevice >= -1, "estop.subdevice", "must be >= 0 or -1 (auto)");
  require(estop.channel >= 0 && (estop.source != "digital" || estop.channel < 32), "estop.channel",
          "must be a DIO line 0..31 (digital) or an AI channel >= 0 (analog)");
  require(std::isfinite(estop.threshold), "estop.threshold", "must be finite (V)");
  for (int l = 0; l < trigger::kLineCount; ++l) {
    require(estop.source != "digital" || estop.subdevice != triggers.subdevice || triggers.lines[l] != estop.channel,
            "estop.channel", "is also a trigger output line");
  }
  require(timing == "software" || timing == "hardware", "timing",
          "must be 'software' or 'hardware', got '" + timing + "'");
  require(std::isfinite(sample_period) && sample_period > 0.0, "sample_period", "must be > 0 (s)");
  for (const auto& [field, name] : {std::pair<const char*, std::string>{"ai_aref", ai_aref},
                                    std::pair<const char*, std::string>{"ao_aref", ao_aref}}) {
    try {
      parseAnalogReference(name);
    } catch (const std::invalid_argument& e) {
      throw xystage_params::ConfigError(field, e.what());
    }
  }
  validateAuxInputs(aux_inputs);
  for (int i = 0; i < static_cast<int>(aux_inputs.size()); ++i) {
    requireRelated(aux_inputs[i].channel != ai_channels[0] && aux_inputs[i].channel != ai_channels[1],
                   {element("aux_inputs", i) + ".channel", "ai_channels"}, "must not be a sensor channel");
  }
}

}  // namespace xystage_driver
