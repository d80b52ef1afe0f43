// Hardware backend: an NI-6221-class DAQ through comedilib. Two analog inputs read the position
// sensors' conditioned outputs (E-509, 0..10 V), two analog outputs drive the amplifier inputs
// (E-503, 0..10 V of the card's +-10 V range). Conversions between raw codes and volts use comedilib's own
// functions: the calibration polynomials (comedi_get_softcal_converter for soft-calibrated boards such
// as the M-series 6221, comedi_get_hardcal_converter otherwise) with comedi_to_physical /
// comedi_from_physical, or the nominal range with comedi_to_phys / comedi_from_phys.
#pragma once

#include <comedilib.h>

#include <array>
#include <atomic>
#include <string>
#include <vector>

#include "xystage_driver/comedi_config.h"
#include "xystage_driver/comedi_cycle_io.h"
#include "xystage_driver/comedi_scan_reader.h"
#include "xystage_driver/scan_pacer.h"
#include "xystage_driver/device.h"
#include "xystage_driver/heartbeat.h"

namespace xystage_driver {

/// Index of the narrowest voltage range (UNIT_volt) that covers [low, high]; -1 when none does.
int chooseComediRange(const std::vector<comedi_range>& ranges, double low, double high);

/// Raw code <-> volts for one channel, with comedilib's conversion functions. Real-time safe methods.
class ComediChannelConverter {
 public:
  ComediChannelConverter() = default;
  /// Nominal linear conversion of `range` (comedi_to_phys / comedi_from_phys).
  ComediChannelConverter(const comedi_range& range, lsampl_t maxdata);
  /// Calibrated conversion: `to_physical` and `from_physical` polynomials; `range` bounds the output.
  ComediChannelConverter(const comedi_range& range, lsampl_t maxdata, const comedi_polynomial_t& to_physical,
                         const comedi_polynomial_t& from_physical);
  /// An input channel: only codes -> volts is calibrated (a soft-calibration file holds only the to-physical
  /// polynomial of an analog input; a cubic one has no inverse in the file); fromVolts() is nominal.
  static ComediChannelConverter input(const comedi_range& range, lsampl_t maxdata, const comedi_polynomial_t& to);
  /// An output channel: only volts -> codes is calibrated (the file's from-physical polynomial); toVolts() is nominal.
  static ComediChannelConverter output(const comedi_range& range, lsampl_t maxdata, const comedi_polynomial_t& from);

  double toVolts(lsampl_t raw) const noexcept;
  /// Volts clamped to the range first, then converted and clamped to [0, maxdata].
  lsampl_t fromVolts(double volts) const noexcept;
  /// True when a direction is calibrated.
  bool calibrated() const { return calibrated_to_ || calibrated_from_; }
  const comedi_range& range() const { return range_; }
  lsampl_t maxdata() const { return maxdata_; }

 private:
  comedi_range range_{0.0, 1.0, UNIT_volt};
  lsampl_t maxdata_ = 1;
  bool calibrated_to_ = false, calibrated_from_ = false;
  comedi_polynomial_t to_physical_{};
  comedi_polynomial_t from_physical_{};
};

/// Per-axis scaling on top of the converters: position = sensor_gain * volts + sensor_offset;
/// output volts = output_gain * command + output_offset, clamped to the stage's voltage limits.
class ComediAxisScaling {
 public:
  ComediAxisScaling() = default;
  ComediAxisScaling(const AxisCalibration& calibration, double voltage_min, double voltage_max)
      : calibration_(calibration), voltage_min_(voltage_min), voltage_max_(voltage_max) {}
  double position(double sensor_volts) const noexcept {
    return calibration_.sensor_gain * sensor_volts + calibration_.sensor_offset;
  }
  double outputVolts(double command) const noexcept;

 private:
  AxisCalibration calibration_;
  double voltage_min_ = 0.0, voltage_max_ = 10.0;
};

/// With timing "hardware" the device is also the loop's ScanSource: its analog-input command paces the loop.
class ComediDevice final : public Device, public ScanSource {
 public:
  /// Throws std::invalid_argument for an invalid configuration (no hardware access). `publish_heartbeat`: every
  /// write() beats defaultHeartbeatFile(device_file) for the guard (heartbeat.h); the guard's own device does not.
  explicit ComediDevice(const ComediConfig& config, bool publish_heartbeat = true);
  ~ComediDevice() override { close(); }

  /// Opens the device file, finds subdevices, checks channels, picks ranges, loads calibration.
  /// Every failure gives one message naming the device file; nothing is left open.
  bool open(std::string* why_not) override;
  void close() noexcept override;
  bool isOpen() const noexcept override { return device_ != nullptr; }
  std::string description() const override;
  const DeviceLimits& limits() const noexcept override { return config_.limits; }
  const AxisCalibration& calibration(int axis) const noexcept override { return config_.axes[axis]; }

  std::vector<AuxInputConfig> auxInputs() const override { return config_.aux_inputs; }

  bool read(DeviceReading& reading) noexcept override;
  /// Stored for the next write(), which puts them on the mapped DIO lines (comedi/triggers) in its list.
  void setTriggerOutputs(std::uint32_t lines) noexcept override { trigger_lines_ = lines; }
  bool write(const AxisArray& voltage) noexcept override;

  /// This device with timing "hardware", else nullptr.
  ScanSource* scanSource() noexcept override { return hardware_timed_ ? this : nullptr; }
  bool startScans(std::string* why_not) override { return scans_.start(why_not); }
  std::uint64_t waitForScans() noexcept override { return scans_.waitForScans(); }

  /// What open() chose, for the log: subdevices, ranges, calibration source.
  std::string setupSummary() const { return summary_; }
  /// "comedi /dev/comedi0: comedi_data_read of analog-input subdevice 0 channel 1 failed (<reason>)" (per_channel)
  /// or "comedi /dev/comedi0: comedi_do_insnlist of the cycle's reads (analog-input subdevice 0 channels 0,1)
  /// failed (<reason>)" (insn_list), the first failure of each kind since the last call, with " (N failed calls)"
  /// when there were more.
  std::string takeIoErrorDetail() override;
  /// Library calls (ioctls on a board) of one read() and one write(): 1 and 1 with io insn_list.
  int callsPerRead() const { return io_.callsPerRead(); }
  int callsPerWrite() const { return io_.callsPerWrite(); }
  /// The heartbeat file this device beats ("" when it does not).
  std::string heartbeatFile() const { return publish_heartbeat_ ? defaultHeartbeatFile(config_.device_file) : ""; }

 private:
  // The steps of open(); each returns false with *what saying why.
  bool openFile(std::string* what);
  bool findSubdevice(int wanted, int type, const char* name, unsigned* out, std::string* what);
  bool findSubdevices(std::string* what);
  bool checkChannels(std::string* what);
  bool pickRange(unsigned subdevice, unsigned channel, int wanted, double low, double high, const char* name,
                 unsigned* out, std::string* what);
  bool pickRanges(std::string* what);
  /// Calibration (none | softcal | hardcal, auto chosen by the subdevice's flags) and the converters of both axes.
  bool loadConverters(std::string* source, std::string* what);
  bool loadAxisConverters(int axis, const std::string& mode, comedi_calibration_t* calibration,
                          const std::string& path, std::string* what);
  std::string describeSetup(const std::string& calibration_source) const;
  bool startHeartbeat(std::string* what);
  // comedi_signals.cpp: the auxiliary inputs, the e-stop and the trigger lines, and the cycle's lists.
  bool configureSignals(std::string* what);
  bool configureDigitalLines(std::string* what);
  void configureCycleIo();
  /// Aux values and the e-stop of `reading` from the latest codes and digital word.
  void fillSignals(DeviceReading& reading, std::uint32_t failed, unsigned digital) const noexcept;
  /// The DIO word of the stored trigger lines.
  unsigned dioBits() const noexcept;
  bool configureScans(std::string* what);
  bool readScan(DeviceReading& reading) noexcept;

  ComediConfig config_;
  comedi_t* device_ = nullptr;
  unsigned ai_subdevice_ = 0, ao_subdevice_ = 0;
  unsigned ai_range_ = 0, ao_range_ = 0;
  int ai_aref_ = AREF_DIFF, ao_aref_ = AREF_GROUND;
  std::array<ComediChannelConverter, kAxisCount> ai_{};
  std::array<ComediChannelConverter, kAxisCount> ao_{};
  std::array<ComediAxisScaling, kAxisCount> scaling_{};
  ComediIoStyle io_style_ = ComediIoStyle::kInsnList;
  ComediCycleIo io_;
  std::array<ComediChannel, ComediCycleIo::kMaxInputs> scan_inputs_{};  // the analog inputs, in list/scan order
  int scan_input_count_ = kAxisCount;
  int estop_input_ = -1;  ///< index of the analog e-stop among the inputs, -1 = none
  std::array<ComediChannelConverter, kAuxInputCount> aux_{};
  ComediChannelConverter estop_converter_;
  int dio_subdevice_ = -1;
  ComediDigitalLines digital_in_, digital_out_;
  std::uint32_t trigger_lines_ = 0;  // loop thread
  bool hardware_timed_ = false;
  ComediScanReader scans_;
  std::atomic<bool> scan_failure_reported_{false};
  std::array<lsampl_t, ComediCycleIo::kMaxInputs> input_codes_{};
  std::array<lsampl_t, ComediCycleIo::kMaxOutputs> output_codes_{};
  std::string summary_;
  bool publish_heartbeat_ = true;
  HeartbeatMapping heartbeat_;
  /// The first failure of one kind of call since the detail was last taken, recorded by the loop thread. It
  /// stays until taken, even when the next call succeeds: every failure latches DEVICE_ERROR, and a one-sample
  /// failure erased by the next good call left a DEVICE_ERROR that named nothing.
  struct IoErrorRecord {
    std::atomic<int> bit_plus_one{0};  ///< the failure-mask bit (ComediCycleIo) + 1 of that failure; 0 = none
    std::atomic<int> error{0};         ///< comedi_errno() of that failure
    std::atomic<std::uint32_t> failures{0};
    void record(int bit, int error_number) noexcept;
    /// Records every failed call of a read()/write() failure mask.
    void recordMask(std::uint32_t mask, ComediIoStyle style, int error_number) noexcept;
  };
  IoErrorRecord read_error_, write_error_;
};

}  // namespace xystage_driver
