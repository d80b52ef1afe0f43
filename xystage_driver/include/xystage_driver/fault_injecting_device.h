// A Device decorator that adds the faults that are not the device's own, for reliability tests on the
// simulator: a controller stall (reported in every reading's status as a live kControllerStalled
// condition, so that the loop enters its safe state and refuses a reset while the stall persists) and a
// loop overrun (every write busy-waits the given time, making the cycle late) and the e-stop input (every
// reading reports DeviceReading::estop asserted, as a board's e-stop line would). Every other fault is
// forwarded to the wrapped device; kNone clears both its own and the device's faults.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "xystage_driver/device.h"

namespace xystage_driver {

class FaultInjectingDevice final : public Device {
 public:
  /// `sample_period` s: an overrun is refused above 1000 sample periods.
  FaultInjectingDevice(std::unique_ptr<Device> inner, double sample_period);
  /// Wraps `inner` without owning it (it must outlive this object).
  FaultInjectingDevice(Device& inner, double sample_period) : inner_(&inner), sample_period_(sample_period) {}

  Device& inner() noexcept { return *inner_; }

  // ---- not real-time safe ----
  bool open(std::string* why_not) override { return inner_->open(why_not); }
  void close() noexcept override { inner_->close(); }
  bool isOpen() const noexcept override { return inner_->isOpen(); }
  std::string description() const override { return inner_->description(); }
  const DeviceLimits& limits() const noexcept override { return inner_->limits(); }
  const AxisCalibration& calibration(int axis) const noexcept override { return inner_->calibration(axis); }
  std::vector<AuxInputConfig> auxInputs() const override { return inner_->auxInputs(); }
  /// Thread-safe: may be called while the loop runs. Durations count readings from now.
  bool injectFault(const FaultInjection& fault, std::string* why_not) override;

  // ---- real-time safe ----
  bool read(DeviceReading& reading) noexcept override;
  bool write(const AxisArray& voltage) noexcept override;
  void setTriggerOutputs(std::uint32_t lines) noexcept override { inner_->setTriggerOutputs(lines); }
  /// Forwards, and counts the skipped slots as readings (fault durations stay in loop samples).
  void elapse(std::uint64_t periods) noexcept override;

 private:
  std::unique_ptr<Device> owned_;
  Device* inner_;
  const double sample_period_;
  std::atomic<std::uint64_t> reads_{0};  // readings so far = the loop's sample index of the next one
  std::atomic<bool> stall_{false};
  std::atomic<std::uint64_t> stall_until_{0};  // 0 = until cleared
  std::atomic<bool> estop_{false};
  std::atomic<std::uint64_t> estop_until_{0};  // 0 = until cleared
  std::atomic<double> overrun_seconds_{0.0};
  std::atomic<std::uint64_t> overrun_until_{0};
};

}  // namespace xystage_driver
