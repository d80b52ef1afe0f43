#include "xystage_driver/loop_core.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace xystage_driver {

namespace {
bool finite(const AxisArray& a) {
  return std::isfinite(a[0]) && std::isfinite(a[1]);
}
}  // namespace

LoopCore::LoopCore(Device& device, const LoopConfig& config)
    : device_(device),
      config_((config.validate(), config)),
      safety_(config_.safety, config_.sample_period, config_.initial_voltage),
      ramp_(config_.stop_ramp_time, config_.rest_voltage, config_.sample_period),
      estop_ramp_(config_.stop_ramp_time, config_.rest_voltage, config_.sample_period),
      openloop_(config_.initial_voltage) {}

void LoopCore::prepareStart() noexcept {
  ramp_.cancel();
  estop_ramp_.cancel();
  slot_.clear();
}

const Sample& LoopCore::cycle(std::uint32_t pacing_flags, std::uint64_t skipped) noexcept {
  // More than 2^32 skipped slots (2.5 days at 20 kHz in one stall) are recorded as 2^32 - 1; the index is exact.
  const auto skipped32 = static_cast<std::uint32_t>(std::min<std::uint64_t>(skipped, 0xffffffffu));
  const std::uint64_t index = index_ + skipped;
  const double time = index * config_.sample_period;
  const double elapsed = (1.0 + static_cast<double>(skipped)) * config_.sample_period;  // since the previous sample

  if (skipped > 0) device_.elapse(skipped);  // the slots it skipped passed for the plant too
  DeviceReading reading;
  if (!device_.read(reading)) reading.status |= fault::kDeviceError;
  const std::uint32_t live = safety_.checkInput(reading);

  Measurement measurement;
  measurement.index = index;
  measurement.time = time;
  measurement.position = reading.position;
  measurement.skipped = skipped32;
  measurement.aux = reading.aux;
  slot_.serve([&](const LawSlot::Request& r) { return handle(r, measurement, live); });
  if (live & fault::kFaultMask) enterSafeState(live & fault::kFaultMask, measurement);
  if ((live & fault::kEStop) && config_.safety.estop_action == EStopAction::kRamp && !estop_ramp_.active()) {
    estop_ramp_.begin(safety_.lastCommand());
  }
  measurement.flags = safety_.flags(live);

  ControlOutput output;
  output.reference = reading.position;
  output.command = safety_.lastCommand();
  ControlLaw* law = slot_.law();
  if (!safety_.safe()) {
    if (law) {
      const bool watch = update_clock_ != nullptr && config_.safety.controller_timeout > 0.0;
      const std::int64_t t0 = watch ? update_clock_() : 0;
      law->update(measurement, elapsed, output);
      if (watch && (update_clock_() - t0) * 1e-9 > config_.safety.controller_timeout) {
        enterSafeState(fault::kControllerStalled, measurement);
      }
      if (!finite(output.command)) enterSafeState(fault::kControllerStalled, measurement);
    } else {
      AxisArray open_loop;
      if (readOpenLoop(&open_loop)) output.command = open_loop;
      if (!finite(output.command)) enterSafeState(fault::kCommandNan, measurement);
    }
  }
  if (safety_.safe()) {
    output.command = safety_.lastCommand();  // hold the last safe output
    if (estop_ramp_.active()) output.command = estop_ramp_.next();
    output.mode = {ControllerMode::kOff, ControllerMode::kOff};
    output.flags = 0;
    output.triggers = trigger::kNone;
  }
  if (ramp_.active()) {  // stopping: to rest, also from the safe state (the law is detached; nothing else commands)
    output.command = ramp_.next();
    output.mode = {ControllerMode::kOff, ControllerMode::kOff};
    output.flags = 0;
    output.triggers = trigger::kNone;
  }
  // The law's own output limit (SATURATED_X/Y) and the driver's clamp to the voltage range both count.
  const std::uint32_t status = safety_.limitOutput(output.command) |
                               (output.flags & (fault::kSaturatedX | fault::kSaturatedY));
  device_.setTriggerOutputs(output.triggers);
  if (!device_.write(output.command)) enterSafeState(fault::kDeviceError, measurement);
  const std::uint32_t chatter = safety_.checkOscillation(output.command, index);
  if (chatter) enterSafeState(chatter, measurement);  // from the next sample on the output holds this command

  sample_.index = index;
  sample_.time = time;
  sample_.reference = output.reference;
  sample_.position = reading.position;
  sample_.command = output.command;
  sample_.feedforward = output.feedforward;
  sample_.mode = output.mode;
  sample_.flags = safety_.flags(live) | status | pacing_flags | (skipped > 0 ? fault::kSamplesSkipped : 0u);
  sample_.skipped_before = skipped32;
  sample_.triggers = output.triggers;
  sample_.aux = reading.aux;
  last_measurement_ = measurement;
  last_live_ = live;
  fault_flags_.store(sample_.flags, std::memory_order_relaxed);
  latest_.write(sample_);
  index_ = index + 1;
  samples_.store(index_, std::memory_order_release);
  return sample_;
}

LawSlot::Reply LoopCore::handle(const LawSlot::Request& request, const Measurement& measurement,
                                std::uint32_t live) noexcept {
  LawSlot::Reply reply;
  switch (request.kind) {
    case LawSlot::Kind::kAttach:
      if (slot_.law() == nullptr && !safety_.safe() && !ramp_.active() && request.law != nullptr) {
        request.law->starting(measurement, safety_.lastCommand());
        slot_.install(request.law);
        reply.ok = true;
      }
      break;
    case LawSlot::Kind::kDetach:
      if (slot_.law() != nullptr && slot_.law() == request.law) {
        if (!safety_.safe()) slot_.law()->stopping(measurement);
        slot_.release();
        // Hold the last command; follow only open-loop commands given after this point.
        openloop_seen_ = openloop_.version();
      }
      reply.ok = true;
      break;
    case LawSlot::Kind::kLatch:  // a fault the driver saw outside the loop (the ROS master lost): hold from here
      enterSafeState(request.faults & fault::kFaultMask, measurement);
      reply.ok = true;
      reply.flags = request.faults & fault::kFaultMask;
      break;
    case LawSlot::Kind::kReset: {
      const bool was_safe = safety_.safe();
      const SafetyFilter::ResetResult r = safety_.reset(live);
      reply.ok = r.ok;
      reply.flags = r.flags;
      if (was_safe && r.ok) {
        estop_ramp_.cancel();  // the output stays where the ramp left it: the law restarts from there
        safe_flag_.store(false, std::memory_order_release);
        if (slot_.law()) slot_.law()->starting(measurement, safety_.lastCommand());
      }
      break;
    }
  }
  return reply;
}

void LoopCore::serveRequests() noexcept {
  slot_.serve([&](const LawSlot::Request& r) { return handle(r, last_measurement_, last_live_); });
}

void LoopCore::refuseRequests() noexcept {
  slot_.serve([](const LawSlot::Request&) { return LawSlot::Reply{}; });
}

void LoopCore::enterSafeState(std::uint32_t faults, const Measurement& measurement) noexcept {
  if (!safety_.latch(faults)) return;
  safe_flag_.store(true, std::memory_order_release);
  if (slot_.law()) slot_.law()->stopping(measurement);
}

void LoopCore::beginStopRamp() noexcept {
  releaseLaw();
  ramp_.begin(safety_.lastCommand());
}

void LoopCore::releaseLaw() noexcept {
  if (slot_.law()) slot_.law()->stopping(last_measurement_);
  slot_.release();
}

TimeDemand LoopCore::demand(std::uint64_t next_index) const noexcept {
  if (ramp_.active() || slot_.waiting() > 0) return TimeDemand::kBusy;
  if (safety_.safe()) return TimeDemand::kIdle;
  if (const ControlLaw* law = slot_.law()) return law->demand(next_index);
  return openloop_.version() != openloop_read_ ? TimeDemand::kBusy : TimeDemand::kIdle;
}

bool LoopCore::readOpenLoop(AxisArray* command) noexcept {
  openloop_read_ = openloop_.version();
  if (openloop_read_ == openloop_seen_) return false;
  return openloop_.tryRead(command, 16);  // writer busy for 16 attempts: keep the previous command this sample
}

bool LoopCore::setVoltageCommand(const AxisArray& voltage, std::string* why_not) {
  if (!finite(voltage)) {
    if (why_not) *why_not = "voltage command is not finite";
    return false;
  }
  openloop_.write(voltage);
  return true;
}

bool LoopCore::attachable(ControlLaw* law, std::string* why_not) const {
  auto fail = [&](const std::string& m) {
    if (why_not) *why_not = m;
    return false;
  };
  if (law == nullptr) return fail("no control law given");
  if (slot_.claimed() != nullptr) return fail("another control law is attached");
  if (safeState()) {
    std::ostringstream m;
    m << "the loop is in its safe state (fault flags 0x" << std::hex << faultFlags() << "); reset the fault first";
    return fail(m.str());
  }
  return true;
}

bool LoopCore::resetOutcome(const LawSlot::Reply& reply, std::string* why_not, std::uint32_t* cleared) {
  if (!reply.ok) {
    if (why_not) *why_not = SafetyFilter::explainRefusal(reply.flags);
    return false;
  }
  if (cleared) *cleared = reply.flags;
  return true;
}

}  // namespace xystage_driver
