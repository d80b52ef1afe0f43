#include "xystage_control/control/notch_filter.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace xystage_control {

BiquadCoefficients BiquadCoefficients::notch(const NotchSpec& spec, double sample_period) {
  if (!spec.enabled()) return BiquadCoefficients{};
  if (!(sample_period > 0.0)) throw std::invalid_argument("notch: sample period must be > 0 s");
  const double nyquist = 0.5 / sample_period;
  if (!std::isfinite(spec.frequency) || spec.frequency >= nyquist) {
    throw std::invalid_argument("notch: centre frequency " + std::to_string(spec.frequency) +
                                " Hz must be below the Nyquist frequency " + std::to_string(nyquist) + " Hz");
  }
  if (!(spec.width > 0.0) || !std::isfinite(spec.width)) throw std::invalid_argument("notch: width must be > 0 Hz");
  if (!(spec.depth >= 0.0 && spec.depth < 1.0)) throw std::invalid_argument("notch: depth must be in [0, 1)");
  // Bilinear transform s = K (z - 1)/(z + 1) with K chosen so that w0 maps exactly onto f0.
  const double w0 = 2.0 * M_PI * spec.frequency;
  const double k = w0 / std::tan(w0 * sample_period / 2.0);
  const double zeta = spec.width / (2.0 * spec.frequency);
  const double num_mid = 2.0 * spec.depth * zeta * w0 * k;
  const double den_mid = 2.0 * zeta * w0 * k;
  const double k2 = k * k, w02 = w0 * w0;
  const double a0 = k2 + den_mid + w02;
  BiquadCoefficients c;
  c.b0 = (k2 + num_mid + w02) / a0;
  c.b1 = 2.0 * (w02 - k2) / a0;
  c.b2 = (k2 - num_mid + w02) / a0;
  c.a1 = 2.0 * (w02 - k2) / a0;
  c.a2 = (k2 - den_mid + w02) / a0;
  return c;
}

}  // namespace xystage_control
