#include "xystage_control/control/feedforward.h"

#include <cmath>
#include <stdexcept>

#include "xystage_control/control/loop_design.h"

namespace xystage_control {

double PeriodicSignal::evaluate(double time) const {
  double value = offset;
  for (const HarmonicTerm& t : terms) value += t.amplitude * std::sin(2.0 * M_PI * t.frequency * time + t.phase);
  return value;
}

PeriodicSignal triangleSeries(double offset, double amplitude, double frequency, int odd_harmonics) {
  PeriodicSignal s;
  s.offset = offset;
  for (int i = 0; i < odd_harmonics; ++i) {
    const int k = 2 * i + 1;
    const double sign = (i % 2 == 0) ? 1.0 : -1.0;  // (-1)^((k-1)/2)
    s.terms.push_back({k * frequency, 8.0 * amplitude / (M_PI * M_PI) * sign / (k * k), 0.0});
  }
  return s;
}

double unitTriangle(double phase) {
  return (2.0 / M_PI) * std::asin(std::sin(phase));
}

InverseModel::InverseModel(const xystage_driver::TransferFunction& plant, double sample_period)
    : plant_(xystage_driver::DiscreteStateSpace::zeroOrderHold(plant, sample_period)),
      sample_period_(sample_period),
      dc_gain_(plant.dcGain()) {
  if (!(std::abs(dc_gain_) > 0.0)) throw std::invalid_argument("InverseModel: plant has zero DC gain");
}

std::complex<double> InverseModel::response(double frequency_hz) const {
  return discreteFrequencyResponse(plant_, frequency_hz, sample_period_);
}

PeriodicSignal InverseModel::invert(const PeriodicSignal& position) const {
  PeriodicSignal input;
  input.offset = staticInput(position.offset);
  for (const HarmonicTerm& t : position.terms) {
    const std::complex<double> g = response(t.frequency);
    input.terms.push_back({t.frequency, t.amplitude / std::abs(g), t.phase - std::arg(g)});
  }
  return input;
}

}  // namespace xystage_control
