#include "xystage_driver/safety_filter.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace xystage_driver {

std::string describeFaultFlags(std::uint32_t flags) {
  static const std::pair<std::uint32_t, const char*> kNames[] = {
      {fault::kSensorNan, "SENSOR_NAN"},           {fault::kSensorRange, "SENSOR_RANGE"},
      {fault::kSensorStuck, "SENSOR_STUCK"},       {fault::kControllerStalled, "CONTROLLER_STALLED"},
      {fault::kCommandNan, "COMMAND_NAN"},         {fault::kDeviceError, "DEVICE_ERROR"},
      {fault::kOscillation, "OSCILLATION"},        {fault::kMasterLost, "MASTER_LOST"},
      {fault::kEStop, "ESTOP"},
      {fault::kSaturatedX, "SATURATED_X"},
      {fault::kSaturatedY, "SATURATED_Y"},         {fault::kSlewLimited, "SLEW_LIMITED"},
      {fault::kDeadlineMissed, "DEADLINE_MISSED"}, {fault::kSamplesSkipped, "SAMPLES_SKIPPED"},
      {fault::kScanBacklog, "SCAN_BACKLOG"},       {fault::kAcquisitionOverrun, "ACQUISITION_OVERRUN"},
      {fault::kSafeState, "SAFE_STATE"}};
  std::string out;
  for (const auto& [bit, name] : kNames) {
    if (flags & bit) out += (out.empty() ? "" : "|") + std::string(name);
  }
  return out.empty() ? "NONE" : out;
}

SafetyFilter::SafetyFilter(const SafetyConfig& config, double sample_period, const AxisArray& initial_command)
    : config_(config),
      max_step_(config.slew_rate > 0.0 ? config.slew_rate * sample_period : INFINITY),
      last_command_(initial_command),
      window_samples_(static_cast<std::uint64_t>(std::llround(config.oscillation_window / sample_period))) {
  for (auto& s : saturated_) s.store(0, std::memory_order_relaxed);
}

std::uint32_t SafetyFilter::checkInput(const DeviceReading& reading) noexcept {
  std::uint32_t flags = reading.status & fault::kFaultMask;
  if (reading.estop) flags |= fault::kEStop;
  for (int a = 0; a < kAxisCount; ++a) {
    const double p = reading.position[a];
    if (!std::isfinite(p)) {
      flags |= fault::kSensorNan;
      stuck_count_[a] = 0;
      continue;
    }
    if (p < config_.position_min[a] || p > config_.position_max[a]) flags |= fault::kSensorRange;
    if (config_.stuck_samples > 0) {
      if (have_last_position_ && p == last_position_[a]) {
        if (stuck_count_[a] == 0) stuck_reference_command_[a] = last_command_[a];
        if (stuck_count_[a] < config_.stuck_samples) ++stuck_count_[a];
        if (stuck_count_[a] >= config_.stuck_samples &&
            std::abs(last_command_[a] - stuck_reference_command_[a]) > config_.stuck_command_change) {
          flags |= fault::kSensorStuck;
        }
      } else {
        stuck_count_[a] = 0;
      }
    }
    last_position_[a] = p;
  }
  have_last_position_ = true;
  return flags;
}

std::uint32_t SafetyFilter::limitOutput(AxisArray& command) noexcept {
  std::uint32_t flags = 0;
  for (int a = 0; a < kAxisCount; ++a) {
    double u = command[a];
    if (!std::isfinite(u)) {
      flags |= fault::kCommandNan;
      u = last_command_[a];
    }
    if (u < config_.voltage_min[a] || u > config_.voltage_max[a]) {
      flags |= a == kAxisX ? fault::kSaturatedX : fault::kSaturatedY;
      saturated_[a].fetch_add(1, std::memory_order_relaxed);
      u = std::clamp(u, config_.voltage_min[a], config_.voltage_max[a]);
    }
    const double step = u - last_command_[a];
    if (std::abs(step) > max_step_) {
      flags |= fault::kSlewLimited;
      u = last_command_[a] + std::copysign(max_step_, step);
    }
    command[a] = u;
  }
  if (flags & fault::kSlewLimited) slew_limited_.fetch_add(1, std::memory_order_relaxed);
  last_command_ = command;
  return flags;
}

bool SafetyFilter::turned(ReversalTrack& t, double u) const noexcept {
  const double swing = config_.oscillation_swing;
  if (!t.started) {
    t.started = true;
    t.high = t.low = u;
    return false;
  }
  if (t.direction >= 0) t.high = std::max(t.high, u);
  if (t.direction <= 0) t.low = std::min(t.low, u);
  if (t.direction >= 0 && u <= t.high - swing) {  // came down a full swing from the top
    const bool turn = t.direction > 0;            // the first move of all is not a reversal
    t.direction = -1;
    t.low = u;
    return turn;
  }
  if (t.direction <= 0 && u >= t.low + swing) {  // went up a full swing from the bottom
    const bool turn = t.direction < 0;
    t.direction = +1;
    t.high = u;
    return turn;
  }
  return false;
}

std::uint32_t SafetyFilter::turnsInWindow(const ReversalTrack& t, std::uint64_t index) const noexcept {
  std::uint32_t n = 0;
  for (std::uint32_t k = 0; k < std::min(t.count, config_.oscillation_reversals); ++k) {
    if (index - t.turns[k] <= window_samples_) ++n;
  }
  return n;
}

std::uint32_t SafetyFilter::checkOscillation(const AxisArray& command, std::uint64_t index) noexcept {
  if (config_.oscillation_swing <= 0.0) return 0;
  std::uint32_t flags = 0;
  const std::uint32_t size = config_.oscillation_reversals;
  for (int a = 0; a < kAxisCount; ++a) {
    ReversalTrack& t = reversal_[a];
    if (!turned(t, command[a])) continue;
    t.turns[t.head] = index;
    t.head = (t.head + 1) % size;
    if (t.count < size) ++t.count;
    const std::uint32_t recent = turnsInWindow(t, index);
    if (recent > reversals_peak_.load(std::memory_order_relaxed))
      reversals_peak_.store(recent, std::memory_order_relaxed);
    // The ring's oldest entry (at head) is the size-th most recent turn.
    if (t.count == size && index - t.turns[t.head] <= window_samples_) flags |= fault::kOscillation;
  }
  return flags;
}

bool SafetyFilter::latch(std::uint32_t faults) noexcept {
  latched_ |= faults;
  if (safe_) return false;
  safe_ = true;
  faults_entered_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

SafetyFilter::ResetResult SafetyFilter::reset(std::uint32_t live) noexcept {
  ResetResult r;
  if (!safe_) {
    r.ok = true;
    return r;
  }
  const std::uint32_t persisting = live & fault::kFaultMask;
  if (persisting != 0) {
    r.flags = persisting;
    return r;
  }
  r.ok = true;
  r.flags = latched_;
  latched_ = 0;
  safe_ = false;
  for (auto& c : stuck_count_) c = 0;
  for (auto& t : reversal_) t = ReversalTrack{};  // the chatter that tripped is history; count afresh
  return r;
}

SafetyCounters SafetyFilter::counters() const noexcept {
  SafetyCounters c;
  for (int a = 0; a < kAxisCount; ++a) c.saturated[a] = saturated_[a].load(std::memory_order_relaxed);
  c.slew_limited = slew_limited_.load(std::memory_order_relaxed);
  c.faults = faults_entered_.load(std::memory_order_relaxed);
  c.reversals_peak = reversals_peak_.load(std::memory_order_relaxed);
  return c;
}

std::string SafetyFilter::explainRefusal(std::uint32_t flags) {
  std::ostringstream m;
  m << "fault still present (flags 0x" << std::hex << flags << std::dec << ")";
  if (flags & fault::kSensorNan) m << ": sensor reads NaN";
  if (flags & fault::kSensorRange) m << ": sensor reading outside its range";
  if (flags & fault::kSensorStuck) m << ": sensor stuck";
  if (flags & fault::kControllerStalled) m << ": controller stall injected";
  if (flags & fault::kDeviceError) m << ": device error";
  if (flags & fault::kOscillation) m << ": command oscillating";
  if (flags & fault::kEStop) m << ": the e-stop input is still asserted (release it, then reset)";
  return m.str();
}

}  // namespace xystage_driver
