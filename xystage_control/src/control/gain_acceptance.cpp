#include "xystage_control/control/gain_acceptance.h"

namespace xystage_control {

GainAcceptance acceptGains(const PidGains& gains, const xystage_driver::DiscreteStateSpace& plant, double sample_period,
                           bool allow_unstable) {
  GainAcceptance a;
  a.parameters = PidParameters::make(gains, sample_period);
  a.margins = computeMargins(a.parameters, plant, sample_period);
  a.shortfall = marginShortfall(a.margins, MarginRequirement{});
  a.accepted = a.shortfall.empty() || allow_unstable;
  return a;
}

}  // namespace xystage_control
