#include "xystage_driver/driver_config.h"

#include <algorithm>
#include <cmath>

#include "xystage_params/config_error.h"

namespace xystage_driver {

using xystage_params::element;
using xystage_params::nested;
using xystage_params::require;
using xystage_params::requireRelated;

void DriverConfig::derive() {
  loop.safety.voltage_min = stage.voltage_min;
  loop.safety.voltage_max = stage.voltage_max;
  for (int a = 0; a < kAxisCount; ++a) {
    loop.safety.position_min[a] = stage.travel_min[a] - position_margin;
    loop.safety.position_max[a] = stage.travel_max[a] + position_margin;
  }
  simulator.sample_period = loop.sample_period;
  simulator.limits = stage;
  simulator.calibration = calibration;
  comedi.limits = stage;
  comedi.axes = calibration;
  simulator.aux_inputs = aux_inputs;
  comedi.aux_inputs = auxInputConfigs(aux_inputs);
  comedi.sample_period = loop.sample_period;
}

void DriverConfig::validate() const {
  require(backend == "simulator" || backend == "comedi", "backend", "must be 'simulator' or 'comedi'");
  nested("stage.", [&] { stage.validate(); });
  for (int a = 0; a < kAxisCount; ++a) nested(element("calibration", a) + ".", [&] { calibration[a].validate(); });
  require(std::isfinite(position_margin) && position_margin >= 0.0, "position_margin", "must be >= 0 m");
  require(exposure.controller_loss_action == "hold" || exposure.controller_loss_action == "ramp",
          "exposure.controller_loss_action", "must be 'hold' or 'ramp'");
  require(std::isfinite(exposure.controller_loss_shutdown_after) && exposure.controller_loss_shutdown_after >= 0.0,
          "exposure.controller_loss_shutdown_after", "must be >= 0 s (0 = never shut down)");
  require(std::isfinite(recorder_gate.max_lead) && recorder_gate.max_lead >= 0.0, "recorder_gate.max_lead",
          "must be >= 0 s of loop time (0 = do not follow the recorder)");
  require(std::isfinite(recorder_gate.stall_timeout) && recorder_gate.stall_timeout > 0.0,
          "recorder_gate.stall_timeout", "must be > 0 s");
  // The aux inputs first, under the driver's own field names (the backends repeat these rules).
  if (backend == "simulator") {
    validateSimulatedAuxInputs(aux_inputs, simulator.detector.enabled, "simulator.detector.enabled");
  }
  if (backend == "comedi") {
    validateAuxInputs(auxInputConfigs(aux_inputs));
    for (int i = 0; i < static_cast<int>(aux_inputs.size()); ++i) {
      const int channel = aux_inputs[i].input.channel;
      requireRelated(channel != comedi.ai_channels[0] && channel != comedi.ai_channels[1],
                     {element("aux_inputs", i) + ".channel", "comedi.ai_channels"},
                     "an auxiliary input must not use a sensor channel (" + std::to_string(channel) + ")");
    }
  }
  nested("loop.", [&] { loop.validate(); });
  nested("master_loss.", [&] { master_loss.validate(); });
  if (backend == "simulator") nested("simulator.", [&] { simulator.validate(); });
  if (backend == "comedi") {
    nested("comedi.", [&] { comedi.validate(); });
    requireRelated(comedi.timing != "hardware" || loop.pacing != Pacing::kLockstep, {"comedi.timing", "loop.pacing"},
                   "hardware timing paces the loop by the board's scan clock: it needs 'realtime' pacing (lockstep "
                   "is the simulator's)");
    requireRelated(comedi.timing != "hardware" || loop.on_missed_deadline == MissedDeadlinePolicy::kSkip,
                   {"comedi.timing", "loop.on_missed_deadline"},
                   "hardware timing keeps every sample on the board's scan grid (a backlog is skipped): "
                   "on_missed_deadline must be 'skip'");
    requireRelated(loop.pacing != Pacing::kLockstep, {"loop.pacing", "backend"},
                   "'lockstep' is only for the simulator; hardware runs in 'realtime'");
  }
  const double max_rate = 1.0 / loop.sample_period;
  const std::string in_range = "must be in (0, 1/sample_period = " + std::to_string(max_rate) + "] Hz";
  requireRelated(publish.state_rate > 0.0 && publish.state_rate <= max_rate,
                 {"publish.state_rate", "loop.sample_period"}, "state_rate " + in_range);
  requireRelated(publish.joint_state_rate >= 0.0 && publish.joint_state_rate <= max_rate,
                 {"publish.joint_state_rate", "loop.sample_period"}, "joint_state_rate " + in_range + " (0 = off)");
  require(publish.samples_per_block >= 1 && publish.samples_per_block <= 100000, "publish.samples_per_block",
          "must be in 1..100000");
  requireRelated(publish.clock_period >= loop.sample_period, {"publish.clock_period", "loop.sample_period"},
                 "clock_period must be >= sample_period");
  require(publish.diagnostic_period > 0.0, "publish.diagnostic_period", "must be > 0 s");
}

std::uint32_t decimation(double rate, double sample_period) {
  if (!(rate > 0.0)) return 0;
  return static_cast<std::uint32_t>(std::max(1.0, std::round(1.0 / (rate * sample_period))));
}

}  // namespace xystage_driver
