#include "xystage_driver/comedi_device.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace xystage_driver {

int chooseComediRange(const std::vector<comedi_range>& ranges, double low, double high) {
  int best = -1;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const comedi_range& r = ranges[i];
    if (r.unit != UNIT_volt || r.min > low || r.max < high) continue;
    if (best < 0 || (r.max - r.min) < (ranges[best].max - ranges[best].min)) best = static_cast<int>(i);
  }
  return best;
}

ComediChannelConverter::ComediChannelConverter(const comedi_range& range, lsampl_t maxdata)
    : range_(range), maxdata_(maxdata) {}

ComediChannelConverter::ComediChannelConverter(const comedi_range& range, lsampl_t maxdata,
                                               const comedi_polynomial_t& to_physical,
                                               const comedi_polynomial_t& from_physical)
    : range_(range), maxdata_(maxdata), calibrated_(true), to_physical_(to_physical), from_physical_(from_physical) {}

double ComediChannelConverter::toVolts(lsampl_t raw) const noexcept {
  if (calibrated_) return comedi_to_physical(raw, &to_physical_);
  comedi_range range = range_;  // comedi_to_phys takes a non-const pointer
  return comedi_to_phys(raw, &range, maxdata_);
}

lsampl_t ComediChannelConverter::fromVolts(double volts) const noexcept {
  if (!std::isfinite(volts)) volts = range_.min;
  volts = std::clamp(volts, range_.min, range_.max);
  if (calibrated_) {
    // The calibration polynomial may map the range edges slightly beyond the codes: clamp the code.
    const double code = std::round([&] {
      double x = volts - from_physical_.expansion_origin, term = 1.0, sum = 0.0;
      for (unsigned i = 0; i <= from_physical_.order; ++i) sum += from_physical_.coefficients[i] * term, term *= x;
      return sum;
    }());
    if (code <= 0.0) return 0;
    if (code >= static_cast<double>(maxdata_)) return maxdata_;
    return std::min(comedi_from_physical(volts, &from_physical_), maxdata_);
  }
  comedi_range range = range_;
  return comedi_from_phys(volts, &range, maxdata_);
}

double ComediAxisScaling::outputVolts(double command) const noexcept {
  const double v = calibration_.output_gain * command + calibration_.output_offset;
  if (!std::isfinite(v)) return voltage_min_;
  return std::clamp(v, voltage_min_, voltage_max_);
}

ComediDevice::ComediDevice(const ComediConfig& config) : config_(config) {
  config_.validate();
  ai_aref_ = parseAnalogReference(config_.ai_aref);
  ao_aref_ = parseAnalogReference(config_.ao_aref);
  for (int a = 0; a < kAxisCount; ++a) {
    scaling_[a] = ComediAxisScaling(config_.axes[a], config_.limits.voltage_min[a], config_.limits.voltage_max[a]);
  }
}

std::string ComediDevice::description() const {
  return "comedi " + config_.device_file;
}

void ComediDevice::close() noexcept {
  if (device_ != nullptr) comedi_close(device_);
  device_ = nullptr;
}

namespace {
std::string comediError() {
  return comedi_strerror(comedi_errno());
}
}  // namespace

bool ComediDevice::open(std::string* why_not) {
  close();
  const std::string file = config_.device_file;
  std::ostringstream summary;
  auto fail = [&](const std::string& what) {
    if (why_not) *why_not = "comedi device " + file + ": " + what;
    close();
    return false;
  };
  comedi_loglevel(0);  // errors are reported by this class, once, not printed by the library
  // A reading at the rail is a number (the safety layer's range check catches it), not NaN.
  comedi_set_global_oor_behavior(COMEDI_OOR_NUMBER);
  device_ = comedi_open(file.c_str());
  if (device_ == nullptr)
    return fail("cannot open (" + comediError() + "); is the board present and its driver loaded?");

  auto find_subdevice = [&](int wanted, int type, const char* name, unsigned* out) {
    if (wanted >= 0) {
      if (comedi_get_subdevice_type(device_, wanted) != type) {
        return fail(std::string("subdevice ") + std::to_string(wanted) + " is not an " + name + " subdevice");
      }
      *out = static_cast<unsigned>(wanted);
      return true;
    }
    const int found = comedi_find_subdevice_by_type(device_, type, 0);
    if (found < 0) return fail(std::string("has no ") + name + " subdevice");
    *out = static_cast<unsigned>(found);
    return true;
  };
  if (!find_subdevice(config_.ai_subdevice, COMEDI_SUBD_AI, "analog-input", &ai_subdevice_)) return false;
  if (!find_subdevice(config_.ao_subdevice, COMEDI_SUBD_AO, "analog-output", &ao_subdevice_)) return false;

  // Ranges: all channels of an NI board share the range table; pick on the X channel, check both.
  auto ranges_of = [&](unsigned subdevice, unsigned channel) {
    std::vector<comedi_range> ranges;
    const int n = comedi_get_n_ranges(device_, subdevice, channel);
    for (int i = 0; i < n; ++i) {
      const comedi_range* r = comedi_get_range(device_, subdevice, channel, i);
      if (r) ranges.push_back(*r);
    }
    return ranges;
  };
  auto pick_range = [&](unsigned subdevice, unsigned channel, int wanted, double low, double high, const char* what,
                        unsigned* out) {
    const std::vector<comedi_range> ranges = ranges_of(subdevice, channel);
    int index = wanted;
    if (index < 0) index = chooseComediRange(ranges, low, high);
    if (index < 0 || index >= static_cast<int>(ranges.size())) {
      std::ostringstream m;
      m << what << " subdevice " << subdevice << " channel " << channel << " has no voltage range covering [" << low
        << ", " << high << "] V" << (wanted >= 0 ? " (configured range " + std::to_string(wanted) + ")" : "");
      return fail(m.str());
    }
    const comedi_range& r = ranges[index];
    if (r.min > low || r.max < high) {
      std::ostringstream m;
      m << what << " range " << index << " [" << r.min << ", " << r.max << "] V does not cover [" << low << ", " << high
        << "] V";
      return fail(m.str());
    }
    *out = static_cast<unsigned>(index);
    return true;
  };
  const double vmin = std::min(config_.limits.voltage_min[0], config_.limits.voltage_min[1]);
  const double vmax = std::max(config_.limits.voltage_max[0], config_.limits.voltage_max[1]);
  for (int a = 0; a < kAxisCount; ++a) {
    const int ai_channels = comedi_get_n_channels(device_, ai_subdevice_);
    const int ao_channels = comedi_get_n_channels(device_, ao_subdevice_);
    if (config_.ai_channels[a] >= ai_channels) {
      return fail("analog-input channel " + std::to_string(config_.ai_channels[a]) + " does not exist (" +
                  std::to_string(ai_channels) + " channels)");
    }
    if (config_.ao_channels[a] >= ao_channels) {
      return fail("analog-output channel " + std::to_string(config_.ao_channels[a]) + " does not exist (" +
                  std::to_string(ao_channels) + " channels)");
    }
  }
  if (!pick_range(ai_subdevice_, config_.ai_channels[0], config_.ai_range, config_.ai_min, config_.ai_max,
                  "analog-input", &ai_range_))
    return false;
  if (!pick_range(ao_subdevice_, config_.ao_channels[0], config_.ao_range, vmin, vmax, "analog-output", &ao_range_))
    return false;

  // Calibration.
  const bool soft = (comedi_get_subdevice_flags(device_, ai_subdevice_) & SDF_SOFT_CALIBRATED) != 0;
  std::string mode = config_.calibration;
  if (mode == "auto") mode = soft ? "softcal" : "hardcal";
  comedi_calibration_t* calibration = nullptr;
  std::string calibration_source = "nominal range (no calibration)";
  if (mode == "softcal") {
    std::string path = config_.calibration_file;
    if (path.empty()) {
      char* default_path = comedi_get_default_calibration_path(device_);
      if (default_path) path = default_path, std::free(default_path);
    }
    calibration = path.empty() ? nullptr : comedi_parse_calibration_file(path.c_str());
    if (calibration == nullptr) {
      return fail("soft calibration file '" + path +
                  "' cannot be read; run comedi_soft_calibrate, give ~comedi/calibration_file, "
                  "or set ~comedi/calibration to 'none'");
    }
    calibration_source = "softcal " + path;
  }
  for (int a = 0; a < kAxisCount; ++a) {
    const unsigned ai_ch = config_.ai_channels[a], ao_ch = config_.ao_channels[a];
    const comedi_range ai_r = *comedi_get_range(device_, ai_subdevice_, ai_ch, ai_range_);
    const comedi_range ao_r = *comedi_get_range(device_, ao_subdevice_, ao_ch, ao_range_);
    const lsampl_t ai_max = comedi_get_maxdata(device_, ai_subdevice_, ai_ch);
    const lsampl_t ao_max = comedi_get_maxdata(device_, ao_subdevice_, ao_ch);
    if (mode == "none") {
      ai_[a] = ComediChannelConverter(ai_r, ai_max);
      ao_[a] = ComediChannelConverter(ao_r, ao_max);
      continue;
    }
    comedi_polynomial_t ai_to{}, ai_from{}, ao_to{}, ao_from{};
    int rc = 0;
    if (mode == "softcal") {
      rc |= comedi_get_softcal_converter(ai_subdevice_, ai_ch, ai_range_, COMEDI_TO_PHYSICAL, calibration, &ai_to);
      rc |= comedi_get_softcal_converter(ai_subdevice_, ai_ch, ai_range_, COMEDI_FROM_PHYSICAL, calibration, &ai_from);
      rc |= comedi_get_softcal_converter(ao_subdevice_, ao_ch, ao_range_, COMEDI_TO_PHYSICAL, calibration, &ao_to);
      rc |= comedi_get_softcal_converter(ao_subdevice_, ao_ch, ao_range_, COMEDI_FROM_PHYSICAL, calibration, &ao_from);
    } else {
      rc |= comedi_get_hardcal_converter(device_, ai_subdevice_, ai_ch, ai_range_, COMEDI_TO_PHYSICAL, &ai_to);
      rc |= comedi_get_hardcal_converter(device_, ai_subdevice_, ai_ch, ai_range_, COMEDI_FROM_PHYSICAL, &ai_from);
      rc |= comedi_get_hardcal_converter(device_, ao_subdevice_, ao_ch, ao_range_, COMEDI_TO_PHYSICAL, &ao_to);
      rc |= comedi_get_hardcal_converter(device_, ao_subdevice_, ao_ch, ao_range_, COMEDI_FROM_PHYSICAL, &ao_from);
    }
    if (rc < 0) {
      if (calibration) comedi_cleanup_calibration(calibration);
      return fail("no " + mode + " converter for channel " + std::to_string(ai_ch) + "/" + std::to_string(ao_ch) +
                  " in the chosen ranges (" + comediError() + ")");
    }
    ai_[a] = ComediChannelConverter(ai_r, ai_max, ai_to, ai_from);
    ao_[a] = ComediChannelConverter(ao_r, ao_max, ao_to, ao_from);
    if (mode == "hardcal") calibration_source = "hardcal";
  }
  if (calibration) comedi_cleanup_calibration(calibration);

  summary << "AI subdevice " << ai_subdevice_ << " channels " << config_.ai_channels[0] << "," << config_.ai_channels[1]
          << " range " << ai_range_ << " [" << ai_[0].range().min << ", " << ai_[0].range().max << "] V; AO subdevice "
          << ao_subdevice_ << " channels " << config_.ao_channels[0] << "," << config_.ao_channels[1] << " range "
          << ao_range_ << " [" << ao_[0].range().min << ", " << ao_[0].range().max << "] V; " << calibration_source;
  summary_ = summary.str();
  return true;
}

bool ComediDevice::read(DeviceReading& reading) noexcept {
  reading.status = fault::kNone;
  if (device_ == nullptr) {
    reading.status = fault::kDeviceError;
    return false;
  }
  for (int a = 0; a < kAxisCount; ++a) {
    lsampl_t raw = 0;
    if (comedi_data_read(device_, ai_subdevice_, config_.ai_channels[a], ai_range_, ai_aref_, &raw) < 0) {
      reading.status = fault::kDeviceError;
      reading.position[a] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    reading.position[a] = scaling_[a].position(ai_[a].toVolts(raw));
  }
  return reading.status == fault::kNone;
}

bool ComediDevice::write(const AxisArray& voltage) noexcept {
  if (device_ == nullptr) return false;
  bool ok = true;
  for (int a = 0; a < kAxisCount; ++a) {
    const lsampl_t raw = ao_[a].fromVolts(scaling_[a].outputVolts(voltage[a]));
    if (comedi_data_write(device_, ao_subdevice_, config_.ao_channels[a], ao_range_, ao_aref_, raw) < 0) ok = false;
  }
  return ok;
}

}  // namespace xystage_driver
