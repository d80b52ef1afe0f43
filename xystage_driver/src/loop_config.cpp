#include "xystage_driver/loop_config.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace xystage_driver {

Pacing parsePacing(const std::string& name) {
  if (name == "realtime") return Pacing::kRealtime;
  if (name == "lockstep") return Pacing::kLockstep;
  throw std::invalid_argument("pacing must be 'realtime' or 'lockstep', got '" + name + "'");
}

const char* pacingName(Pacing pacing) {
  switch (pacing) {
    case Pacing::kRealtime: return "realtime";
    case Pacing::kLockstep: return "lockstep";
  }
  return "?";
}

void LoopConfig::validate() const {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("loop: " + what);
  };
  require(sample_period > 0.0 && std::isfinite(sample_period), "sample_period must be > 0 s");
  require(lockstep_max_speed >= 0.0 && std::isfinite(lockstep_max_speed), "lockstep_max_speed must be >= 0 (0 = unbounded)");
  require(ring_capacity >= 2, "ring_capacity must be >= 2 samples");
  require(drain_block >= 1, "drain_block must be >= 1");
  require(spin_margin >= 0.0 && spin_margin < 1.0, "spin_margin must be in [0, 1) s");
  require(priority >= 1 && priority <= 99, "priority must be in 1..99");
  require(safety.slew_rate >= 0.0 && std::isfinite(safety.slew_rate), "safety.slew_rate must be >= 0 V/s");
  require(safety.controller_timeout >= 0.0, "safety.controller_timeout must be >= 0 s");
  require(safety.stuck_command_change >= 0.0, "safety.stuck_command_change must be >= 0 V");
  require(safety.oscillation_swing >= 0.0 && std::isfinite(safety.oscillation_swing),
          "safety.oscillation_swing must be >= 0 V (0 = off)");
  require(safety.oscillation_reversals >= 2 && safety.oscillation_reversals <= kMaxOscillationReversals,
          "safety.oscillation_reversals must be in 2.." + std::to_string(kMaxOscillationReversals));
  require(safety.oscillation_window >= sample_period && std::isfinite(safety.oscillation_window),
          "safety.oscillation_window must be >= sample_period (s)");
  for (int a = 0; a < kAxisCount; ++a) {
    const std::string ax = a == kAxisX ? "x" : "y";
    require(safety.voltage_max[a] > safety.voltage_min[a], "safety.voltage_max[" + ax + "] must exceed voltage_min");
    require(safety.position_max[a] > safety.position_min[a], "safety.position_max[" + ax + "] must exceed position_min");
    require(std::isfinite(initial_voltage[a]) && initial_voltage[a] >= safety.voltage_min[a] &&
                initial_voltage[a] <= safety.voltage_max[a],
            "initial_voltage[" + ax + "] must lie in the voltage range");
    require(std::isfinite(rest_voltage[a]) && rest_voltage[a] >= safety.voltage_min[a] &&
                rest_voltage[a] <= safety.voltage_max[a],
            "stop rest_voltage[" + ax + "] must lie in the voltage range");
  }
  require(std::isfinite(stop_ramp_time) && stop_ramp_time >= 0.0 && stop_ramp_time <= 60.0,
          "stop ramp_time must be in [0, 60] s");
  if (stop_ramp_time > 0.0 && safety.slew_rate > 0.0) {
    // A ramp steeper than the slew limit would end before the output got to rest.
    const double widest = std::max(safety.voltage_max[0] - safety.voltage_min[0], safety.voltage_max[1] - safety.voltage_min[1]);
    require(stop_ramp_time >= widest / safety.slew_rate,
            "stop ramp_time must be >= the voltage range / safety.slew_rate (" + std::to_string(widest / safety.slew_rate) +
                " s), or the slew limit cuts the ramp short");
  }
}

}  // namespace xystage_driver
