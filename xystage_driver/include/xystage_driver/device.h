// The stage's I/O device as the sample loop sees it: two position sensors in, two amplifier voltages
// out. Backends: SimulatedStage (the default, simulated_stage.h) and ComediDevice (an NI-6221-class DAQ).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "xystage_driver/sample.h"

namespace xystage_driver {

class ScanSource;

/// Linear calibration of one axis: position = sensor_gain * sensor_voltage + sensor_offset, and
/// output_voltage = output_gain * command + output_offset (the DAC voltage for a commanded amplifier
/// input voltage; identity by default).
struct AxisCalibration {
  double sensor_gain = 5.0e-6;     ///< m/V: the E-509 maps the sensor range onto 0..10 V
  double sensor_offset = -5.0e-6;  ///< m, position at 0 V sensor output
  double output_gain = 1.0;        ///< V/V
  double output_offset = 0.0;      ///< V
  /// Throws xystage_params::ConfigError naming the field (gains finite and non-zero, offsets finite).
  void validate() const;
};

/// Physical limits of the stage (config/stage.yaml). The safety layer enforces them.
struct DeviceLimits {
  AxisArray voltage_min{0.0, 0.0};         ///< V, amplifier input range
  AxisArray voltage_max{10.0, 10.0};       ///< V
  AxisArray travel_min{0.0, 0.0};          ///< m
  AxisArray travel_max{41.0e-6, 41.0e-6};  ///< m
  /// Throws xystage_params::ConfigError naming the field ("voltage_max[1]": max above min on each axis).
  void validate() const;
};

/// One auxiliary analog input (driver ~aux_inputs): value = scale * volts + offset, in `unit`.
struct AuxInputConfig {
  std::string name;         ///< e.g. "detector"; unique
  int channel = -1;         ///< board AI channel (hardware backends)
  int range = 0;            ///< board range index (hardware backends)
  double scale = 1.0;       ///< unit per V
  double offset = 0.0;      ///< unit at 0 V
  std::string unit = "V";
};

/// What the device reports each cycle.
struct DeviceReading {
  AxisArray position{};                 ///< m, calibrated
  std::uint32_t status = fault::kNone;  ///< fault:: bits the device itself detected (e.g. kDeviceError)
  AuxArray aux{};                       ///< auxiliary inputs in their units (the first auxInputCount() are used)
  bool estop = false;                   ///< the e-stop input is asserted this sample
};

/// Kinds of injectable faults; numerically identical to xystage_msgs/InjectFault.
enum class FaultKind : std::uint8_t {
  kNone = 0,
  kSensorNan = 1,
  kSensorStuck = 2,
  kSensorJump = 3,
  kSensorDropout = 4,
  kAmplifierSaturation = 5,
  kControllerStall = 6,
  kLoopOverrun = 7,
  kEStop = 8,  ///< assert the e-stop input
};

/// A fault to inject: `value` as documented in InjectFault.srv, `duration_samples` 0 = until cleared.
struct FaultInjection {
  FaultKind kind = FaultKind::kNone;
  int axis = kAxisX;
  double value = 0.0;
  std::uint64_t duration_samples = 0;
};

class Device {
 public:
  virtual ~Device() = default;

  // ---- not real-time safe ----

  /// Acquire the device. Returns false and says why (naming the device file or parameter) on failure;
  /// never throws for a missing or wrong device.
  virtual bool open(std::string* why_not) = 0;
  /// Release the device; idempotent.
  virtual void close() noexcept = 0;
  virtual bool isOpen() const noexcept = 0;
  /// Human-readable backend and device name, e.g. "simulator (seed 1)" or "comedi /dev/comedi0".
  virtual std::string description() const = 0;
  virtual const DeviceLimits& limits() const noexcept = 0;
  virtual const AxisCalibration& calibration(int axis) const noexcept = 0;
  /// The auxiliary inputs this device samples (at most kAuxInputCount), in the order of DeviceReading::aux.
  virtual std::vector<AuxInputConfig> auxInputs() const { return {}; }

  /// The device's hardware scan clock when it paces the loop itself (comedi/timing: hardware), else nullptr.
  virtual ScanSource* scanSource() noexcept { return nullptr; }

  /// Fault injection for reliability tests (sensor and amplifier faults). Thread-safe: may be called
  /// while the loop runs. Backends that cannot fake faults (hardware) refuse with a reason.
  virtual bool injectFault(const FaultInjection& fault, std::string* why_not) {
    (void)fault;
    if (why_not) *why_not = "fault injection is not supported by the " + description() + " backend";
    return false;
  }

  /// The device's own account of its read/write errors since the last call (which channel, the library's
  /// reason), "" when none; for the log line of a DEVICE_ERROR. Thread-safe (the loop thread records them).
  virtual std::string takeIoErrorDetail() { return ""; }

  // ---- real-time safe: called on the loop thread only; no allocation, no locks, no throwing ----

  /// Read both calibrated positions. Returns false (and sets fault::kDeviceError in reading.status) on
  /// an I/O error.
  virtual bool read(DeviceReading& reading) noexcept = 0;
  /// The trigger:: lines the next write() puts on the device's digital outputs, in the same I/O transaction where
  /// the board allows. Devices without digital outputs record or ignore them.
  virtual void setTriggerOutputs(std::uint32_t lines) noexcept { (void)lines; }
  /// Write both amplifier input voltages (V, already range-checked by the safety layer). Returns false on
  /// an I/O error. For the simulator a write also advances the plant by one sample period.
  virtual bool write(const AxisArray& voltage) noexcept = 0;
  /// The loop skipped `periods` sample slots before this cycle (realtime pacing, on_missed_deadline: skip):
  /// nothing was read or written in them. A real stage lived through them in wall time holding the last
  /// output; a device whose plant lives in samples (the simulator) advances through them the same way, so that
  /// the reference, which skips ahead, and the plant stay on one time grid. Hardware: nothing to do.
  virtual void elapse(std::uint64_t periods) noexcept { (void)periods; }
};

}  // namespace xystage_driver
