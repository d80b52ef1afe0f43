#include "xystage_control/control/gain_design.h"

#include <cmath>
#include <string>

#include "xystage_control/control/loop_design.h"
#include "xystage_params/config_error.h"

namespace xystage_control {

using xystage_driver::DiscreteStateSpace;

void GainDesign::validate(double sample_period) const {
  using xystage_params::require;
  using xystage_params::requireRelated;
  require(crossover_frequency > 0.0 && std::isfinite(crossover_frequency), "crossover_frequency", "must be > 0 Hz");
  requireRelated(crossover_frequency < 0.5 / sample_period, {"crossover_frequency", "sample_period"},
                 "crossover_frequency must be below the loop's Nyquist frequency 1 / (2 sample_period) = " +
                     std::to_string(0.5 / sample_period) + " Hz");
  require(phase_margin > 0.0 && phase_margin < 90.0, "phase_margin", "must be in (0, 90) deg (a PI has less than 90)");
  requireRelated(output_min < output_max, {"output_min", "output_max"}, "output_min must be < output_max (V)");
}

PidParameterSet defaultGainSet(const std::array<xystage_driver::TransferFunction, 2>& nominal, double sample_period,
                               const GainDesign& design) {
  PidGains limits;
  limits.output_min = design.output_min;
  limits.output_max = design.output_max;
  limits.anti_windup = design.anti_windup;
  PidParameterSet set;
  for (int a = 0; a < 2; ++a) {
    set[a] = PidParameters::make(
        designPiForPhaseMargin(DiscreteStateSpace::zeroOrderHold(nominal[a], sample_period), design.crossover_frequency,
                               design.phase_margin, sample_period, limits),
        sample_period);
  }
  return set;
}

}  // namespace xystage_control
