// Second-order notch (band-stop) filter for the stage's mechanical resonance, placed in the feedback path.
#pragma once

namespace xystage_control {

/// Where and how deep the notch cuts. Disabled when frequency <= 0.
struct NotchSpec {
  double frequency = 0.0;  ///< Hz, centre; <= 0 disables the notch
  double width = 0.0;      ///< Hz, -3 dB bandwidth of the notch
  double depth = 0.0;      ///< gain at the centre (0 = full notch, 0.1 = -20 dB); 0 <= depth < 1
  bool enabled() const { return frequency > 0.0; }
};

/// Biquad coefficients of H(s) = (s^2 + 2 depth zeta w0 s + w0^2) / (s^2 + 2 zeta w0 s + w0^2),
/// zeta = width / (2 f0), discretised by the bilinear transform pre-warped at f0 so that the centre
/// frequency is exact. DC gain is 1, so a notch never changes the static loop gain.
struct BiquadCoefficients {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;  ///< a0 normalised to 1
  /// Throws std::invalid_argument for a centre at or above the Nyquist frequency, a non-positive width,
  /// or a depth outside [0, 1).
  static BiquadCoefficients notch(const NotchSpec& spec, double sample_period);
};

/// Direct form II transposed biquad. Real-time safe: no allocation, two state variables.
class Biquad {
 public:
  Biquad() = default;
  explicit Biquad(const BiquadCoefficients& c) : c_(c) {}

  // ---- real-time safe ----
  void setCoefficients(const BiquadCoefficients& c) noexcept { c_ = c; }
  double filter(double x) noexcept {
    const double y = c_.b0 * x + s1_;
    s1_ = c_.b1 * x - c_.a1 * y + s2_;
    s2_ = c_.b2 * x - c_.a2 * y;
    return y;
  }
  /// State of a filter that has seen the constant input `value` forever (output == value, DC gain 1):
  /// used to switch the notch in without a bump.
  void setSteadyState(double value) noexcept {
    s2_ = (c_.b2 - c_.a2) * value;
    s1_ = (c_.b1 - c_.a1) * value + s2_;
  }
  const BiquadCoefficients& coefficients() const { return c_; }

 private:
  BiquadCoefficients c_;
  double s1_ = 0.0, s2_ = 0.0;
};

}  // namespace xystage_control
