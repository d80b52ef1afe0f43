// The comedi backend's signals beyond the two axes: auxiliary analog inputs (in the sensors' list or scan,
// converted with the channel's range and the config's scale/offset), the e-stop (a DIO line in the read list, or an
// AI channel against a threshold) and the trigger lines (an INSN_BITS in the write list); and the cycle's lists.
#include <algorithm>
#include <cmath>
#include <limits>

#include "xystage_driver/comedi_device.h"

namespace xystage_driver {

bool ComediDevice::configureSignals(std::string* what) {
  const int ai_channels = comedi_get_n_channels(device_, ai_subdevice_);
  for (std::size_t i = 0; i < config_.aux_inputs.size(); ++i) {
    const AuxInputConfig& aux = config_.aux_inputs[i];
    const std::string name = "auxiliary input '" + aux.name + "'";
    if (aux.channel >= ai_channels) {
      *what = name + ": analog-input channel " + std::to_string(aux.channel) + " does not exist (" +
              std::to_string(ai_channels) + " channels)";
      return false;
    }
    const comedi_range* range = aux.range < comedi_get_n_ranges(device_, ai_subdevice_, aux.channel)
                                    ? comedi_get_range(device_, ai_subdevice_, aux.channel, aux.range)
                                    : nullptr;
    if (range == nullptr || range->unit != UNIT_volt) {
      *what = name + ": analog-input channel " + std::to_string(aux.channel) + " has no voltage range " +
              std::to_string(aux.range);
      return false;
    }
    aux_[i] = ComediChannelConverter(*range, comedi_get_maxdata(device_, ai_subdevice_, aux.channel));
  }
  estop_input_ = -1;
  if (config_.estop.source == "analog") {
    if (config_.estop.channel >= ai_channels) {
      *what = "e-stop: analog-input channel " + std::to_string(config_.estop.channel) + " does not exist";
      return false;
    }
    estop_input_ = kAxisCount + static_cast<int>(config_.aux_inputs.size());
    const comedi_range* range = comedi_get_range(device_, ai_subdevice_, config_.estop.channel, ai_range_);
    if (range == nullptr) {
      *what = "e-stop: analog-input channel " + std::to_string(config_.estop.channel) + " has no range " +
              std::to_string(ai_range_);
      return false;
    }
    estop_converter_ = ComediChannelConverter(*range, comedi_get_maxdata(device_, ai_subdevice_, config_.estop.channel));
  }
  return configureDigitalLines(what);
}

bool ComediDevice::configureDigitalLines(std::string* what) {
  digital_in_ = {};
  digital_out_ = {};
  const bool digital_estop = config_.estop.source == "digital";
  if (!config_.triggers.any() && !digital_estop) return true;
  auto find_dio = [&](int wanted, const char* who, int* out) {
    const int found = wanted >= 0 ? wanted : comedi_find_subdevice_by_type(device_, COMEDI_SUBD_DIO, 0);
    if (found < 0 || comedi_get_subdevice_type(device_, found) != COMEDI_SUBD_DIO) {
      *what = std::string(who) + ": " +
              (wanted >= 0 ? "subdevice " + std::to_string(wanted) + " is not a digital-I/O subdevice"
                           : std::string("the board has no digital-I/O subdevice"));
      return false;
    }
    *out = found;
    return true;
  };
  if (config_.triggers.any()) {
    if (!find_dio(config_.triggers.subdevice, "triggers", &dio_subdevice_)) return false;
    digital_out_.subdevice = dio_subdevice_;
    for (int line : config_.triggers.lines) {
      if (line < 0) continue;
      if (comedi_dio_config(device_, dio_subdevice_, line, COMEDI_OUTPUT) < 0) {
        *what = "triggers: DIO line " + std::to_string(line) + " of subdevice " + std::to_string(dio_subdevice_) +
                " cannot be an output (" + comedi_strerror(comedi_errno()) + ")";
        return false;
      }
      digital_out_.mask |= 1u << line;
    }
  }
  if (digital_estop) {
    int subdevice = -1;
    if (!find_dio(config_.estop.subdevice, "e-stop", &subdevice)) return false;
    if (comedi_dio_config(device_, subdevice, config_.estop.channel, COMEDI_INPUT) < 0) {
      *what = "e-stop: DIO line " + std::to_string(config_.estop.channel) + " of subdevice " +
              std::to_string(subdevice) + " cannot be an input (" + comedi_strerror(comedi_errno()) + ")";
      return false;
    }
    digital_in_.subdevice = subdevice;
    digital_in_.mask = 1u << config_.estop.channel;
  }
  return true;
}

void ComediDevice::configureCycleIo() {
  std::array<ComediChannel, ComediCycleIo::kMaxInputs> inputs{};
  std::array<ComediChannel, ComediCycleIo::kMaxOutputs> outputs{};
  const unsigned aref = static_cast<unsigned>(ai_aref_);
  int n = 0;
  for (int a = 0; a < kAxisCount; ++a) {
    inputs[n++] = {ai_subdevice_, static_cast<unsigned>(config_.ai_channels[a]), ai_range_, aref};
    outputs[a] = {ao_subdevice_, static_cast<unsigned>(config_.ao_channels[a]), ao_range_,
                  static_cast<unsigned>(ao_aref_)};
  }
  for (const AuxInputConfig& aux : config_.aux_inputs) {
    inputs[n++] = {ai_subdevice_, static_cast<unsigned>(aux.channel), static_cast<unsigned>(aux.range), aref};
  }
  if (estop_input_ >= 0) inputs[n++] = {ai_subdevice_, static_cast<unsigned>(config_.estop.channel), ai_range_, aref};
  // Hardware timing: the analog inputs come from the scans; the read list holds only the digital e-stop.
  io_.configure(device_, io_style_, inputs.data(), hardware_timed_ ? 0 : n, outputs.data(), kAxisCount, digital_in_,
                digital_out_);
  scan_inputs_ = inputs;
  scan_input_count_ = n;
}

bool ComediDevice::configureScans(std::string* what) {
  return scans_.configure(device_, ai_subdevice_, scan_inputs_.data(), scan_input_count_, config_.sample_period,
                          what);
}

void ComediDevice::fillSignals(DeviceReading& reading, std::uint32_t failed, unsigned digital) const noexcept {
  for (std::size_t i = 0; i < config_.aux_inputs.size(); ++i) {
    const int input = kAxisCount + static_cast<int>(i);
    const AuxInputConfig& aux = config_.aux_inputs[i];
    reading.aux[i] = (failed & (1u << input)) ? std::numeric_limits<double>::quiet_NaN()
                                              : aux.scale * aux_[i].toVolts(input_codes_[input]) + aux.offset;
  }
  const ComediEStopConfig& e = config_.estop;
  if (digital_in_.subdevice >= 0 && !(failed & ComediCycleIo::kDigitalFailed)) {
    const bool high = (digital >> e.channel) & 1u;
    reading.estop = e.active_low ? !high : high;
  } else if (estop_input_ >= 0 && !(failed & (1u << estop_input_))) {
    const double volts = estop_converter_.toVolts(input_codes_[estop_input_]);
    reading.estop = e.active_low ? volts <= e.threshold : volts >= e.threshold;
  }
}

unsigned ComediDevice::dioBits() const noexcept {
  unsigned bits = 0;
  for (int l = 0; l < trigger::kLineCount; ++l) {
    const int line = config_.triggers.lines[l];
    if (line >= 0 && (trigger_lines_ & (1u << l))) bits |= 1u << line;
  }
  return bits;
}

}  // namespace xystage_driver
