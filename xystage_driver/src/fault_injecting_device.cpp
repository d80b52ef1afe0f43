#include "xystage_driver/fault_injecting_device.h"

#include "xystage_driver/loop_timing.h"

namespace xystage_driver {

FaultInjectingDevice::FaultInjectingDevice(std::unique_ptr<Device> inner, double sample_period)
    : owned_(std::move(inner)), inner_(owned_.get()), sample_period_(sample_period) {}

bool FaultInjectingDevice::injectFault(const FaultInjection& fault, std::string* why_not) {
  const std::uint64_t now = reads_.load(std::memory_order_acquire);
  const std::uint64_t until = fault.duration_samples == 0 ? 0 : now + fault.duration_samples;
  switch (fault.kind) {
    case FaultKind::kNone: {
      stall_.store(false, std::memory_order_release);
      estop_.store(false, std::memory_order_release);
      overrun_seconds_.store(0.0, std::memory_order_release);
      std::string device_reason;
      inner_->injectFault(fault, &device_reason);  // a device without injection has nothing to clear
      return true;
    }
    case FaultKind::kControllerStall:
      stall_until_.store(until, std::memory_order_relaxed);
      stall_.store(true, std::memory_order_release);
      return true;
    case FaultKind::kEStop:
      estop_until_.store(until, std::memory_order_relaxed);
      estop_.store(true, std::memory_order_release);
      return true;
    case FaultKind::kLoopOverrun:
      if (!(fault.value >= 0.0) || fault.value > 1000.0 * sample_period_) {
        if (why_not) *why_not = "loop overrun must be between 0 s and 1000 sample periods";
        return false;
      }
      overrun_until_.store(until, std::memory_order_relaxed);
      overrun_seconds_.store(fault.value, std::memory_order_release);
      return true;
    default:
      return inner_->injectFault(fault, why_not);
  }
}

bool FaultInjectingDevice::read(DeviceReading& reading) noexcept {
  const std::uint64_t index = reads_.load(std::memory_order_relaxed);
  const bool ok = inner_->read(reading);
  if (stall_.load(std::memory_order_acquire)) {
    const std::uint64_t until = stall_until_.load(std::memory_order_relaxed);
    if (until == 0 || index < until) reading.status |= fault::kControllerStalled;
  }
  if (estop_.load(std::memory_order_acquire)) {
    const std::uint64_t until = estop_until_.load(std::memory_order_relaxed);
    if (until == 0 || index < until) reading.estop = true;
  }
  reads_.store(index + 1, std::memory_order_release);
  return ok;
}

void FaultInjectingDevice::elapse(std::uint64_t periods) noexcept {
  inner_->elapse(periods);
  reads_.fetch_add(periods, std::memory_order_relaxed);
}

bool FaultInjectingDevice::write(const AxisArray& voltage) noexcept {
  const bool ok = inner_->write(voltage);
  const double overrun = overrun_seconds_.load(std::memory_order_acquire);
  if (overrun > 0.0) {
    const std::uint64_t until = overrun_until_.load(std::memory_order_relaxed);
    const std::uint64_t index = reads_.load(std::memory_order_relaxed) - 1;  // the sample being written
    if (until == 0 || index < until) {
      const std::int64_t end = monotonicNanoseconds() + static_cast<std::int64_t>(overrun * 1e9);
      while (monotonicNanoseconds() < end) {
      }
    }
  }
  return ok;
}

}  // namespace xystage_driver
