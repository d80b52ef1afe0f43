#include "xystage_driver/comedi_device.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace xystage_driver {

ComediDevice::ComediDevice(const ComediConfig& config, bool publish_heartbeat)
    : config_(config), publish_heartbeat_(publish_heartbeat) {
  config_.validate();
  io_style_ = parseComediIoStyle(config_.io);
  hardware_timed_ = config_.timing == "hardware";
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
  scans_.cancel();
  if (device_ != nullptr) comedi_close(device_);
  device_ = nullptr;
  heartbeat_.markClosed();  // a clean stop: the guard leaves the outputs to the stop ramp
  heartbeat_.unmap();
}

void ComediDevice::IoErrorRecord::record(int bit, int error_number) noexcept {
  int none = 0;
  if (bit_plus_one.compare_exchange_strong(none, bit + 1, std::memory_order_relaxed)) {
    error.store(error_number, std::memory_order_relaxed);
  }
  failures.fetch_add(1, std::memory_order_relaxed);
}

void ComediDevice::IoErrorRecord::recordMask(std::uint32_t mask, ComediIoStyle style, int error_number) noexcept {
  if (style == ComediIoStyle::kInsnList) return record(0, error_number);  // one call failed: the whole list
  for (int bit = 0; bit < 32; ++bit) {
    if (mask & (1u << bit)) record(bit, error_number);
  }
}

std::string ComediDevice::takeIoErrorDetail() {
  std::string detail;
  auto add = [&](IoErrorRecord& r, bool write) {
    const int error = r.error.load(std::memory_order_relaxed);
    const int bit_plus_one = r.bit_plus_one.exchange(0, std::memory_order_relaxed);
    const std::uint32_t failures = r.failures.exchange(0, std::memory_order_relaxed);
    if (bit_plus_one == 0) return;
    if (!detail.empty()) detail += "; ";
    detail += (write ? io_.describeWriteFailure(bit_plus_one - 1) : io_.describeReadFailure(bit_plus_one - 1)) +
              " failed (" + comedi_strerror(error) + ")";
    if (failures > 1) detail += " (" + std::to_string(failures) + " failed calls)";
  };
  add(read_error_, false);
  add(write_error_, true);
  if (hardware_timed_ && scans_.failure() != ComediScanReader::Failure::kNone &&
      !scan_failure_reported_.exchange(true)) {
    detail += (detail.empty() ? "" : "; ") + scans_.describeFailure();
  }
  return detail.empty() ? detail : description() + ": " + detail;
}

namespace {
std::string comediError() {
  return comedi_strerror(comedi_errno());
}
}  // namespace

// open() in its steps; each step returns false with `*what` saying why (open() names the device file).
bool ComediDevice::open(std::string* why_not) {
  close();
  std::string what, calibration_source;
  bool ok = openFile(&what) && findSubdevices(&what) && checkChannels(&what) && pickRanges(&what) &&
                  loadConverters(&calibration_source, &what);
  if (ok) {
    ok = configureSignals(&what);
    if (ok) configureCycleIo();
    ok = ok && (!hardware_timed_ || configureScans(&what));
    summary_ = describeSetup(calibration_source);
  }
  if (!ok || !startHeartbeat(&what)) {
    if (why_not) *why_not = "comedi device " + config_.device_file + ": " + what;
    close();
    return false;
  }
  takeIoErrorDetail();  // nothing from an earlier open is this device's account
  scan_failure_reported_.store(false);
  return true;
}

bool ComediDevice::openFile(std::string* what) {
  comedi_loglevel(0);  // errors are reported by this class, once, not printed by the library
  // A reading at the rail is a number (the safety layer's range check catches it), not NaN.
  comedi_set_global_oor_behavior(COMEDI_OOR_NUMBER);
  device_ = comedi_open(config_.device_file.c_str());
  if (device_ != nullptr) return true;
  *what = "cannot open (" + comediError() + "); is the board present and its driver loaded?";
  return false;
}

bool ComediDevice::findSubdevice(int wanted, int type, const char* name, unsigned* out, std::string* what) {
  if (wanted >= 0) {
    if (comedi_get_subdevice_type(device_, wanted) != type) {
      *what = std::string("subdevice ") + std::to_string(wanted) + " is not an " + name + " subdevice";
      return false;
    }
    *out = static_cast<unsigned>(wanted);
    return true;
  }
  const int found = comedi_find_subdevice_by_type(device_, type, 0);
  if (found < 0) {
    *what = std::string("has no ") + name + " subdevice";
    return false;
  }
  *out = static_cast<unsigned>(found);
  return true;
}

bool ComediDevice::findSubdevices(std::string* what) {
  return findSubdevice(config_.ai_subdevice, COMEDI_SUBD_AI, "analog-input", &ai_subdevice_, what) &&
         findSubdevice(config_.ao_subdevice, COMEDI_SUBD_AO, "analog-output", &ao_subdevice_, what);
}

bool ComediDevice::checkChannels(std::string* what) {
  for (int a = 0; a < kAxisCount; ++a) {
    const int ai_channels = comedi_get_n_channels(device_, ai_subdevice_);
    const int ao_channels = comedi_get_n_channels(device_, ao_subdevice_);
    if (config_.ai_channels[a] >= ai_channels) {
      *what = "analog-input channel " + std::to_string(config_.ai_channels[a]) + " does not exist (" +
              std::to_string(ai_channels) + " channels)";
      return false;
    }
    if (config_.ao_channels[a] >= ao_channels) {
      *what = "analog-output channel " + std::to_string(config_.ao_channels[a]) + " does not exist (" +
              std::to_string(ao_channels) + " channels)";
      return false;
    }
  }
  return true;
}

bool ComediDevice::pickRange(unsigned subdevice, unsigned channel, int wanted, double low, double high,
                             const char* name, unsigned* out, std::string* what) {
  std::vector<comedi_range> ranges;
  const int n = comedi_get_n_ranges(device_, subdevice, channel);
  for (int i = 0; i < n; ++i) {
    const comedi_range* r = comedi_get_range(device_, subdevice, channel, i);
    if (r) ranges.push_back(*r);
  }
  const int index = wanted >= 0 ? wanted : chooseComediRange(ranges, low, high);
  std::ostringstream m;
  if (index < 0 || index >= static_cast<int>(ranges.size())) {
    m << name << " subdevice " << subdevice << " channel " << channel << " has no voltage range covering [" << low
      << ", " << high << "] V" << (wanted >= 0 ? " (configured range " + std::to_string(wanted) + ")" : "");
    *what = m.str();
    return false;
  }
  const comedi_range& r = ranges[index];
  if (r.min > low || r.max < high) {
    m << name << " range " << index << " [" << r.min << ", " << r.max << "] V does not cover [" << low << ", " << high
      << "] V";
    *what = m.str();
    return false;
  }
  *out = static_cast<unsigned>(index);
  return true;
}

bool ComediDevice::pickRanges(std::string* what) {
  // All channels of an NI board share the range table: pick on the X channel.
  const double vmin = std::min(config_.limits.voltage_min[0], config_.limits.voltage_min[1]);
  const double vmax = std::max(config_.limits.voltage_max[0], config_.limits.voltage_max[1]);
  return pickRange(ai_subdevice_, config_.ai_channels[0], config_.ai_range, config_.ai_min, config_.ai_max,
                   "analog-input", &ai_range_, what) &&
         pickRange(ao_subdevice_, config_.ao_channels[0], config_.ao_range, vmin, vmax, "analog-output", &ao_range_,
                   what);
}

bool ComediDevice::loadConverters(std::string* source, std::string* what) {
  const bool soft = (comedi_get_subdevice_flags(device_, ai_subdevice_) & SDF_SOFT_CALIBRATED) != 0;
  std::string mode = config_.calibration;
  if (mode == "auto") mode = soft ? "softcal" : "hardcal";
  *source = "nominal range (no calibration)";
  std::unique_ptr<comedi_calibration_t, void (*)(comedi_calibration_t*)> calibration(nullptr,
                                                                                    comedi_cleanup_calibration);
  std::string path = config_.calibration_file;
  if (mode == "softcal") {
    if (path.empty()) {
      char* default_path = comedi_get_default_calibration_path(device_);
      if (default_path) path = default_path, std::free(default_path);
    }
    if (!path.empty()) calibration.reset(comedi_parse_calibration_file(path.c_str()));
    if (!calibration) {
      *what = "soft calibration file '" + path +
              "' cannot be read; run comedi_soft_calibrate, give ~comedi/calibration_file, "
              "or set ~comedi/calibration to 'none'";
      return false;
    }
    *source = "softcal " + path;
  }
  for (int a = 0; a < kAxisCount; ++a) {
    if (!loadAxisConverters(a, mode, calibration.get(), path, what)) return false;
    if (mode == "hardcal") *source = "hardcal";
  }
  return true;
}

bool ComediDevice::loadAxisConverters(int a, const std::string& mode, comedi_calibration_t* calibration,
                                      const std::string& path, std::string* what) {
  const unsigned ai_ch = config_.ai_channels[a], ao_ch = config_.ao_channels[a];
  const comedi_range ai_r = *comedi_get_range(device_, ai_subdevice_, ai_ch, ai_range_);
  const comedi_range ao_r = *comedi_get_range(device_, ao_subdevice_, ao_ch, ao_range_);
  const lsampl_t ai_max = comedi_get_maxdata(device_, ai_subdevice_, ai_ch);
  const lsampl_t ao_max = comedi_get_maxdata(device_, ao_subdevice_, ao_ch);
  if (mode == "none") {
    ai_[a] = ComediChannelConverter(ai_r, ai_max);
    ao_[a] = ComediChannelConverter(ao_r, ao_max);
    return true;
  }
  // Only the directions used: codes -> volts on the inputs, volts -> codes on the outputs. A soft-calibration
  // file has no from-physical polynomial for an M-series input (found by the fake NI-6221: asking for all
  // four refused every real softcal file).
  comedi_polynomial_t ai_to{}, ao_from{};
  auto converter = [&](unsigned subdevice, unsigned channel, unsigned range, comedi_conversion_direction direction,
                       comedi_polynomial_t* out) {
    return mode == "softcal" ? comedi_get_softcal_converter(subdevice, channel, range, direction, calibration, out)
                             : comedi_get_hardcal_converter(device_, subdevice, channel, range, direction, out);
  };
  const char* failed = nullptr;
  unsigned failed_subdevice = 0, failed_channel = 0, failed_range = 0;
  if (converter(ai_subdevice_, ai_ch, ai_range_, COMEDI_TO_PHYSICAL, &ai_to) < 0) {
    failed = "to-physical converter for analog-input", failed_subdevice = ai_subdevice_;
    failed_channel = ai_ch, failed_range = ai_range_;
  } else if (converter(ao_subdevice_, ao_ch, ao_range_, COMEDI_FROM_PHYSICAL, &ao_from) < 0) {
    failed = "from-physical converter for analog-output", failed_subdevice = ao_subdevice_;
    failed_channel = ao_ch, failed_range = ao_range_;
  }
  if (failed != nullptr) {
    *what = "no " + mode + " " + failed + " subdevice " + std::to_string(failed_subdevice) + " channel " +
            std::to_string(failed_channel) + " range " + std::to_string(failed_range) +
            (mode == "softcal" ? " in " + path : std::string(" (") + comediError() + ")") +
            "; set ~comedi/calibration to 'none' to use the nominal range";
    return false;
  }
  ai_[a] = ComediChannelConverter::input(ai_r, ai_max, ai_to);
  ao_[a] = ComediChannelConverter::output(ao_r, ao_max, ao_from);
  return true;
}

std::string ComediDevice::describeSetup(const std::string& calibration_source) const {
  std::ostringstream summary;
  summary << "AI subdevice " << ai_subdevice_ << " channels " << config_.ai_channels[0] << "," << config_.ai_channels[1]
          << " range " << ai_range_ << " [" << ai_[0].range().min << ", " << ai_[0].range().max << "] V; AO subdevice "
          << ao_subdevice_ << " channels " << config_.ao_channels[0] << "," << config_.ao_channels[1] << " range "
          << ao_range_ << " [" << ao_[0].range().min << ", " << ao_[0].range().max << "] V; " << calibration_source
          << "; io " << config_.io << "; "
          << (hardware_timed_ ? scans_.describeCommand() : std::string("software-timed"));
  return summary.str();
}

bool ComediDevice::startHeartbeat(std::string* what) {
  if (!publish_heartbeat_) return true;
  std::string why;
  if (!heartbeat_.map(heartbeatFile(), &why)) {
    *what = why + "; the comedi guard watches it";
    return false;
  }
  heartbeat_.markRunning();
  return true;
}

bool ComediDevice::read(DeviceReading& reading) noexcept {
  reading.status = fault::kNone;
  if (device_ == nullptr) {
    reading.status = fault::kDeviceError;
    return false;
  }
  if (hardware_timed_) return readScan(reading);
  unsigned digital = 0;
  const std::uint32_t failed = io_.read(input_codes_.data(), &digital);
  if (failed != 0) {
    read_error_.recordMask(failed, io_style_, comedi_errno());
    reading.status = fault::kDeviceError;
  }
  for (int a = 0; a < kAxisCount; ++a) {
    reading.position[a] = (failed & (1u << a)) ? std::numeric_limits<double>::quiet_NaN()
                                               : scaling_[a].position(ai_[a].toVolts(input_codes_[a]));
  }
  fillSignals(reading, failed, digital);
  return reading.status == fault::kNone;
}

bool ComediDevice::readScan(DeviceReading& reading) noexcept {
  if (!scans_.takeNewest(input_codes_.data())) {
    const bool overrun = scans_.failure() == ComediScanReader::Failure::kOverflow;
    reading.status = fault::kDeviceError | (overrun ? fault::kAcquisitionOverrun : 0u);
    reading.position = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    return false;
  }
  for (int a = 0; a < kAxisCount; ++a) reading.position[a] = scaling_[a].position(ai_[a].toVolts(input_codes_[a]));
  unsigned digital = 0;
  const std::uint32_t failed = io_.read(nullptr, &digital);  // the digital e-stop line, when wired: one INSN_BITS
  if (failed != 0) {
    read_error_.recordMask(failed, io_style_, comedi_errno());
    reading.status = fault::kDeviceError;
  }
  fillSignals(reading, failed, digital);
  return failed == 0;
}

bool ComediDevice::write(const AxisArray& voltage) noexcept {
  if (device_ == nullptr) return false;
  for (int a = 0; a < kAxisCount; ++a) output_codes_[a] = ao_[a].fromVolts(scaling_[a].outputVolts(voltage[a]));
  const std::uint32_t failed = io_.write(output_codes_.data(), dioBits());
  if (failed != 0) write_error_.recordMask(failed, io_style_, comedi_errno());
  heartbeat_.beat();  // the guard's sign of life: one relaxed store per cycle
  return failed == 0;
}

}  // namespace xystage_driver
