#include "xystage_driver/loop_config.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "xystage_params/config_error.h"

namespace xystage_driver {

using xystage_params::element;
using xystage_params::nested;
using xystage_params::require;
using xystage_params::requireRelated;

Pacing parsePacing(const std::string& name) {
  if (name == "realtime") return Pacing::kRealtime;
  if (name == "lockstep") return Pacing::kLockstep;
  throw std::invalid_argument("pacing must be 'realtime' or 'lockstep', got '" + name + "'");
}

const char* pacingName(Pacing pacing) {
  switch (pacing) {
    case Pacing::kRealtime:
      return "realtime";
    case Pacing::kLockstep:
      return "lockstep";
  }
  return "?";
}

LockstepIdle parseLockstepIdle(const std::string& name) {
  if (name == "pause") return LockstepIdle::kPause;
  if (name == "run") return LockstepIdle::kRun;
  throw std::invalid_argument("lockstep_idle must be 'pause' or 'run', got '" + name + "'");
}

const char* lockstepIdleName(LockstepIdle idle) {
  switch (idle) {
    case LockstepIdle::kPause:
      return "pause";
    case LockstepIdle::kRun:
      return "run";
  }
  return "?";
}

MissedDeadlinePolicy parseMissedDeadlinePolicy(const std::string& name) {
  if (name == "skip") return MissedDeadlinePolicy::kSkip;
  if (name == "contiguous") return MissedDeadlinePolicy::kContiguous;
  throw std::invalid_argument("on_missed_deadline must be 'skip' or 'contiguous', got '" + name + "'");
}

const char* missedDeadlinePolicyName(MissedDeadlinePolicy policy) {
  switch (policy) {
    case MissedDeadlinePolicy::kSkip:
      return "skip";
    case MissedDeadlinePolicy::kContiguous:
      return "contiguous";
  }
  return "?";
}

EStopAction parseEStopAction(const std::string& name) {
  if (name == "hold") return EStopAction::kHold;
  if (name == "ramp") return EStopAction::kRamp;
  throw std::invalid_argument("estop_action must be 'hold' or 'ramp', got '" + name + "'");
}

const char* estopActionName(EStopAction action) {
  switch (action) {
    case EStopAction::kHold:
      return "hold";
    case EStopAction::kRamp:
      return "ramp";
  }
  return "?";
}

// Field names are LoopConfig's own; the loader (ros_params.cpp) maps them to the parameter keys.
void LoopConfig::validate() const {
  require(std::isfinite(sample_period) && sample_period > 0.0 && sample_period < 1.0, "sample_period",
          "must be in (0, 1) s");
  require(std::isfinite(lockstep_max_speed) && lockstep_max_speed >= 0.0, "lockstep_max_speed",
          "must be >= 0 (0 = unbounded)");
  require(lockstep_idle == LockstepIdle::kPause || lockstep_idle == LockstepIdle::kRun, "lockstep_idle",
          "must be pause or run");
  // Longer than 10 s of loop time at 20 kHz would be "run" in all but name.
  require(lockstep_idle_tail <= 200000, "lockstep_idle_tail", "must be in 0..200000 samples");
  require(ring_capacity >= 2, "ring_capacity", "must be >= 2 samples");
  require(drain_block >= 1, "drain_block", "must be >= 1");
  // Spinning longer than a period would never sleep: the margin is a part of the period.
  requireRelated(std::isfinite(spin_margin) && spin_margin >= 0.0 && spin_margin < sample_period,
                 {"spin_margin", "sample_period"}, "spin_margin must be in [0, sample_period) s");
  require(on_missed_deadline == MissedDeadlinePolicy::kSkip || on_missed_deadline == MissedDeadlinePolicy::kContiguous,
          "on_missed_deadline", "must be skip or contiguous");
  require(priority >= 1 && priority <= 99, "priority", "must be in 1..99");
  require(cpu >= -1, "cpu", "must be a CPU number or -1 (no pinning)");
  nested("safety.", [&] { safety.validate(); });
  requireRelated(std::isfinite(safety.oscillation_window) && safety.oscillation_window >= sample_period,
                 {"safety.oscillation_window", "sample_period"}, "oscillation_window must be >= sample_period (s)");
  for (int a = 0; a < kAxisCount; ++a) {
    for (const auto& [field, v] : {std::pair<std::string, double>{element("initial_voltage", a), initial_voltage[a]},
                                   std::pair<std::string, double>{element("rest_voltage", a), rest_voltage[a]}}) {
      require(std::isfinite(v), field, "must be finite (V)");
      requireRelated(v >= safety.voltage_min[a], {field, element("safety.voltage_min", a)}, "must be >= voltage_min");
      requireRelated(v <= safety.voltage_max[a], {field, element("safety.voltage_max", a)}, "must be <= voltage_max");
    }
  }
  require(std::isfinite(stop_ramp_time) && stop_ramp_time >= 0.0 && stop_ramp_time <= 60.0, "stop_ramp_time",
          "must be in [0, 60] s (0 = hold the last command)");
  require(safety.estop_action == EStopAction::kHold || safety.estop_action == EStopAction::kRamp, "safety.estop_action",
          "must be hold or ramp");
  requireRelated(safety.estop_action != EStopAction::kRamp || stop_ramp_time > 0.0,
                 {"safety.estop_action", "stop_ramp_time"}, "estop_action 'ramp' needs stop_ramp_time > 0 s");
  if (stop_ramp_time > 0.0 && safety.slew_rate > 0.0) {
    // A ramp steeper than the slew limit would end before the output got to rest.
    const double widest =
        std::max(safety.voltage_max[0] - safety.voltage_min[0], safety.voltage_max[1] - safety.voltage_min[1]);
    requireRelated(stop_ramp_time >= widest / safety.slew_rate, {"stop_ramp_time", "safety.slew_rate"},
                   "the stop ramp must be >= the voltage range / slew_rate (" +
                       std::to_string(widest / safety.slew_rate) + " s), or the slew limit cuts the ramp short");
  }
}

void SafetyConfig::validate() const {
  require(std::isfinite(slew_rate) && slew_rate >= 0.0, "slew_rate", "must be >= 0 V/s (0 = off)");
  require(std::isfinite(controller_timeout) && controller_timeout >= 0.0, "controller_timeout",
          "must be >= 0 s (0 = off)");
  require(std::isfinite(stuck_command_change) && stuck_command_change >= 0.0, "stuck_command_change", "must be >= 0 V");
  require(std::isfinite(oscillation_swing) && oscillation_swing >= 0.0, "oscillation_swing",
          "must be >= 0 V (0 = off)");
  require(oscillation_reversals >= 2 && oscillation_reversals <= kMaxOscillationReversals, "oscillation_reversals",
          "must be in 2.." + std::to_string(kMaxOscillationReversals));
  for (int a = 0; a < kAxisCount; ++a) {
    requireRelated(voltage_max[a] > voltage_min[a], {element("voltage_max", a), element("voltage_min", a)},
                   "voltage_max must exceed voltage_min");
    requireRelated(position_max[a] > position_min[a], {element("position_max", a), element("position_min", a)},
                   "position_max must exceed position_min");
  }
}

}  // namespace xystage_driver
