// One axis of the paper's discrete PID, Eq. (44), with what a servo PID needs in practice: output limits,
// a named anti-windup strategy, derivative on the measurement through a first-order filter, an integral
// kept as an output term (bumpless retuning), bumpless mode switching and up to two notch filters.
#pragma once

#include <array>
#include <complex>
#include <cstdint>

#include "xystage_control/control/notch_filter.h"

namespace xystage_control {

enum class AntiWindup : std::uint8_t {
  /// Åström-Hägglund back-calculation: the integral is driven by (saturated - unsaturated) / Tt.
  kBackCalculation = 0,
  /// Conditional integration: no integration while the output is saturated and the error pushes further
  /// into saturation.
  kConditionalIntegration = 1,
};

constexpr int kMaxNotches = 2;

/// Gains and limits of one axis, SI units. Position error in m, output in V.
struct PidGains {
  double kp = 0.0;                      ///< V/m
  double ki = 0.0;                      ///< V/(m s)
  double kd = 0.0;                      ///< V s/m
  double derivative_filter_time = 0.0;  ///< s, time constant of the first-order derivative filter
  AntiWindup anti_windup = AntiWindup::kBackCalculation;
  double tracking_time = 0.0;  ///< s, back-calculation time constant Tt (<= 0: Tt = Ti = kp/ki)
  double output_min = 0.0;     ///< V, amplifier input range
  double output_max = 10.0;    ///< V
  std::array<NotchSpec, kMaxNotches> notches{};

  /// Throws xystage_params::ConfigError (a std::invalid_argument) naming the offending field as the gain
  /// table's key ("kp", "notch1"): negative gain, NaN, min >= max, bad notch.
  void validate(double sample_period) const;
};

/// Gains plus what is derived from them off the real-time path (notch coefficients), so that the loop
/// thread only copies numbers.
struct PidParameters {
  PidGains gains;
  std::array<BiquadCoefficients, kMaxNotches> notch{};
  std::array<bool, kMaxNotches> notch_enabled{false, false};
  double sample_period = 5e-5;  ///< s

  /// Validates and precomputes. Not real-time safe (may throw).
  static PidParameters make(const PidGains& gains, double sample_period);
};

/// The parameters of both axes (x, y): what the loop's law, the gain design and the learning filters share.
using PidParameterSet = std::array<PidParameters, 2>;

/// What one update produced, for recording and tests.
struct PidTerms {
  double proportional = 0.0;  ///< V
  double integral = 0.0;      ///< V, after anti-windup
  double derivative = 0.0;    ///< V
  double feedback = 0.0;      ///< V, after the notch filters
  double output = 0.0;        ///< V, feedforward + feedback, saturated
  bool saturated = false;
};

class AxisPid {
 public:
  AxisPid() = default;
  explicit AxisPid(const PidParameters& parameters) : p_(parameters) { applyNotchCoefficients(); }

  // ---- real-time safe: no allocation, no exceptions ----

  /// Change gains without a jump in the output: the integral absorbs the change of the proportional and
  /// derivative terms at the current error (the integral itself is stored in volts, so a new Ki changes
  /// only its future slope).
  void setParameters(const PidParameters& parameters) noexcept;

  /// Initialise so that the next output with this error and feedforward equals `output` (bumpless start
  /// or switch from another mode): the integral takes up the difference.
  void initialise(double reference, double measured, double feedforward, double output) noexcept;

  /// One sample of Eq. (44): u = u_ff + Kp e + I + D, I += Ki Ts e, D on -measurement, filtered; saturated
  /// to [output_min, output_max] with the configured anti-windup. Non-finite inputs hold the last output.
  /// `periods` > 1: this sample comes that many periods after the previous one (the real-time loop skipped
  /// slots to stay on the wall-clock grid): the integral, the derivative's difference quotient and the
  /// anti-windup run over periods * Ts, so that each keeps its time scale in wall time; the notch filters
  /// take one step (they are sample-time filters; a skip detunes them for that one step). 0 counts as 1.
  PidTerms update(double reference, double measured, double feedforward, std::uint32_t periods = 1) noexcept;

  const PidParameters& parameters() const { return p_; }
  double integral() const { return integral_; }
  double lastOutput() const { return last_output_; }

 private:
  void applyNotchCoefficients() noexcept;

  PidParameters p_;
  std::array<Biquad, kMaxNotches> notch_{};
  double integral_ = 0.0;    // V
  double derivative_ = 0.0;  // V, filtered derivative term
  double last_measured_ = 0.0;
  double last_error_ = 0.0;
  double last_output_ = 0.0;
  bool have_last_ = false;
};

/// Frequency response of the PID's feedback path (without saturation) at f Hz for error input,
/// in the discrete time of the loop: C(z) = Kp + Ki Ts z/(z-1) + Kd (1 - z^-1)/(Tf + Ts - Tf z^-1), times
/// the notches. The derivative acts on the measurement, which for loop analysis is the same as on -e.
std::complex<double> pidFrequencyResponse(const PidParameters& parameters, double frequency_hz);

}  // namespace xystage_control
