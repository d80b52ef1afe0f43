#include "xystage_driver/aux_inputs.h"

#include <cmath>

#include "xystage_params/config_error.h"

namespace xystage_driver {

using xystage_params::element;
using xystage_params::require;
using xystage_params::requireRelated;

namespace {
std::string field(int i, const char* name) {
  return element("aux_inputs", i) + "." + name;
}
}  // namespace

std::vector<AuxInputConfig> auxInputConfigs(const std::vector<AuxInputParams>& params) {
  std::vector<AuxInputConfig> inputs;
  for (const AuxInputParams& p : params) inputs.push_back(p.input);
  return inputs;
}

void validateAuxInputs(const std::vector<AuxInputConfig>& inputs) {
  const int n = static_cast<int>(inputs.size());
  require(n <= kAuxInputCount, "aux_inputs",
          "must list at most " + std::to_string(kAuxInputCount) + " inputs, got " + std::to_string(n));
  for (int i = 0; i < n; ++i) {
    const AuxInputConfig& a = inputs[i];
    require(!a.name.empty(), field(i, "name"), "must not be empty");
    require(a.channel >= 0, field(i, "channel"), "must be a board analog-input channel >= 0");
    require(a.range >= 0, field(i, "range"), "must be a board range index >= 0");
    require(std::isfinite(a.scale) && a.scale != 0.0, field(i, "scale"), "must be finite and non-zero (unit per V)");
    require(std::isfinite(a.offset), field(i, "offset"), "must be finite (unit)");
    require(!a.unit.empty(), field(i, "unit"), "must not be empty (say 'V', 'A', 'counts', ...)");
    for (int j = 0; j < i; ++j) {
      requireRelated(inputs[j].name != a.name, {field(j, "name"), field(i, "name")},
                     "names must be unique: '" + a.name + "' is used twice");
      requireRelated(inputs[j].channel != a.channel, {field(j, "channel"), field(i, "channel")},
                     "channels must differ: " + std::to_string(a.channel) + " is used twice");
    }
  }
}

void validateSimulatedAuxInputs(const std::vector<AuxInputParams>& inputs, bool detector_enabled,
                                const std::string& detector_field) {
  validateAuxInputs(auxInputConfigs(inputs));
  for (int i = 0; i < static_cast<int>(inputs.size()); ++i) {
    const std::string& s = inputs[i].source;
    require(s == "detector" || s == "ground", field(i, "source"), "must be 'detector' or 'ground', got '" + s + "'");
    requireRelated(s != "detector" || detector_enabled, {field(i, "source"), detector_field},
                   "source 'detector' needs the simulator's detector (detector/enabled: true)");
  }
}

SimulatedAuxInputs::SimulatedAuxInputs(const std::vector<AuxInputParams>& inputs, const DetectorConfig& detector,
                                       double sample_period, std::uint64_t seed)
    : configs_(auxInputConfigs(inputs)), count_(static_cast<int>(inputs.size())) {
  validateSimulatedAuxInputs(inputs, detector.enabled);
  if (detector.enabled) {
    xystage_params::nested("detector.", [&] { detector_ = std::make_unique<Detector>(detector, sample_period, seed); });
  }
  for (int i = 0; i < count_; ++i) sources_[i] = inputs[i].source == "detector" ? Source::kDetector : Source::kGround;
}

void SimulatedAuxInputs::reset(const AxisArray& true_position) noexcept {
  if (detector_) detector_->reset(true_position);
}

void SimulatedAuxInputs::read(const AxisArray& true_position, AuxArray& aux) noexcept {
  // One detector reading per sample, shared by every input wired to it.
  const double detector = detector_ ? detector_->read(true_position) : 0.0;
  for (int i = 0; i < count_; ++i) {
    const double volts = sources_[i] == Source::kDetector ? detector : 0.0;
    aux[i] = configs_[i].scale * volts + configs_[i].offset;
  }
}

void SimulatedAuxInputs::advance(const AxisArray& true_position) noexcept {
  if (detector_) detector_->advance(true_position);
}

}  // namespace xystage_driver
