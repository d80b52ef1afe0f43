#include "xystage_control/control/pid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "xystage_params/config_error.h"

namespace xystage_control {
namespace {

void requireNonNegative(double value, const char* field) {
  xystage_params::require(std::isfinite(value) && value >= 0.0, field,
                          "must be finite and >= 0 (got " + std::to_string(value) + ")");
}

}  // namespace

// Field names are the gain table's keys with '/' -> '.' ("kp", "notch1.frequency"), so that the controller's
// loader reports them as the keys of controller.yaml they came from; output_min/max come from stage.yaml.
void PidGains::validate(double sample_period) const {
  requireNonNegative(kp, "kp");
  requireNonNegative(ki, "ki");
  requireNonNegative(kd, "kd");
  requireNonNegative(derivative_filter_time, "derivative_filter_time");
  xystage_params::require(std::isfinite(tracking_time), "tracking_time", "must be finite");
  xystage_params::requireRelated(
      std::isfinite(output_min) && std::isfinite(output_max) && output_min < output_max, {"output_min", "output_max"},
      "output_min must be < output_max (got " + std::to_string(output_min) + ", " + std::to_string(output_max) + " V)");
  xystage_params::require(
      anti_windup == AntiWindup::kBackCalculation || anti_windup == AntiWindup::kConditionalIntegration, "anti_windup",
      "unknown anti_windup strategy");
  // BiquadCoefficients::notch()'s rules (it keeps them for direct use), here with the field each concerns.
  for (int i = 0; i < kMaxNotches; ++i) {
    const NotchSpec& n = notches[i];
    if (!n.enabled()) continue;
    const std::string field = "notch" + std::to_string(i + 1) + ".";
    xystage_params::require(std::isfinite(n.frequency) && n.frequency < 0.5 / sample_period, field + "frequency",
                            "must be below the Nyquist frequency " + std::to_string(0.5 / sample_period) + " Hz");
    xystage_params::require(n.width > 0.0 && std::isfinite(n.width), field + "width", "must be > 0 Hz");
    xystage_params::require(n.depth >= 0.0 && n.depth < 1.0, field + "depth", "must be in [0, 1)");
    BiquadCoefficients::notch(n, sample_period);
  }
}

PidParameters PidParameters::make(const PidGains& gains, double sample_period) {
  if (!(sample_period > 0.0) || !std::isfinite(sample_period)) {
    throw std::invalid_argument("PID: sample period must be > 0 s");
  }
  gains.validate(sample_period);
  PidParameters p;
  p.gains = gains;
  p.sample_period = sample_period;
  for (int i = 0; i < kMaxNotches; ++i) {
    p.notch_enabled[i] = gains.notches[i].enabled();
    p.notch[i] = BiquadCoefficients::notch(gains.notches[i], sample_period);
  }
  return p;
}

void AxisPid::applyNotchCoefficients() noexcept {
  for (int i = 0; i < kMaxNotches; ++i) notch_[i].setCoefficients(p_.notch[i]);
}

void AxisPid::setParameters(const PidParameters& parameters) noexcept {
  const PidGains& old_gains = p_.gains;
  const PidGains& new_gains = parameters.gains;
  if (have_last_) {
    // Keep P + I + D continuous at the current error: the change of the P term goes into the integral.
    // The filtered derivative state is rescaled to the new Kd and the difference absorbed as well.
    const double old_d = derivative_;
    const double new_d = old_gains.kd > 0.0 ? derivative_ * (new_gains.kd / old_gains.kd) : 0.0;
    integral_ += (old_gains.kp - new_gains.kp) * last_error_ + (old_d - new_d);
    derivative_ = new_d;
  }
  const bool notches_changed = [&] {
    for (int i = 0; i < kMaxNotches; ++i) {
      if (parameters.notch_enabled[i] != p_.notch_enabled[i]) return true;
      const BiquadCoefficients& a = parameters.notch[i];
      const BiquadCoefficients& b = p_.notch[i];
      if (a.b0 != b.b0 || a.b1 != b.b1 || a.b2 != b.b2 || a.a1 != b.a1 || a.a2 != b.a2) return true;
    }
    return false;
  }();
  p_ = parameters;
  applyNotchCoefficients();
  if (notches_changed && have_last_) {
    // Restart the notches from the steady state of the current feedback value: no bump, no ringing.
    const double feedback = p_.gains.kp * last_error_ + integral_ + derivative_;
    for (auto& n : notch_) n.setSteadyState(feedback);
  }
}

void AxisPid::initialise(double reference, double measured, double feedforward, double output) noexcept {
  const double error = reference - measured;
  derivative_ = 0.0;
  last_measured_ = measured;
  last_error_ = error;
  const double clamped = std::clamp(output, p_.gains.output_min, p_.gains.output_max);
  integral_ = clamped - feedforward - p_.gains.kp * error;
  for (auto& n : notch_) n.setSteadyState(clamped - feedforward);
  last_output_ = clamped;
  have_last_ = true;
}

PidTerms AxisPid::update(double reference, double measured, double feedforward, std::uint32_t periods) noexcept {
  PidTerms t;
  if (!std::isfinite(reference) || !std::isfinite(measured) || !std::isfinite(feedforward)) {
    // Never propagate NaN into the integral: hold the last safe output.
    t.output = last_output_;
    t.integral = integral_;
    t.saturated = true;
    return t;
  }
  if (!have_last_) {
    last_measured_ = measured;
    have_last_ = true;
  }
  const PidGains& g = p_.gains;
  const double ts = p_.sample_period * static_cast<double>(std::max<std::uint32_t>(periods, 1u));  // since the last
  const double error = reference - measured;
  t.proportional = g.kp * error;
  // Backward-Euler filtered derivative of -y: D = (Tf D_prev - Kd (y - y_prev)) / (Tf + Ts). With Tf = 0
  // and a constant reference this is Eq. (44)'s Kd (e(k) - e(k-1)) / Ts, without the kick of a set-point step.
  derivative_ =
      (g.derivative_filter_time * derivative_ - g.kd * (measured - last_measured_)) / (g.derivative_filter_time + ts);
  t.derivative = derivative_;
  const double integral_candidate = integral_ + g.ki * ts * error;  // Eq. (44): sum_{i=1..k} e(i Ts) Ts
  double feedback = t.proportional + integral_candidate + derivative_;
  for (int i = 0; i < kMaxNotches; ++i) {
    if (p_.notch_enabled[i]) feedback = notch_[i].filter(feedback);
  }
  const double unsaturated = feedforward + feedback;
  const double saturated = std::clamp(unsaturated, g.output_min, g.output_max);
  t.saturated = saturated != unsaturated;
  switch (g.anti_windup) {
    case AntiWindup::kBackCalculation: {
      const double tt = g.tracking_time > 0.0 ? g.tracking_time : (g.ki > 0.0 ? g.kp / g.ki : 0.0);
      // Tt <= Ts would overcorrect (a gain above 1 per sample); fall back to a one-sample reset.
      const double gain = tt > ts ? ts / tt : 1.0;
      integral_ = integral_candidate + (g.ki > 0.0 ? gain * (saturated - unsaturated) : 0.0);
      break;
    }
    case AntiWindup::kConditionalIntegration: {
      const bool pushes_further =
          (unsaturated > g.output_max && error > 0.0) || (unsaturated < g.output_min && error < 0.0);
      if (!pushes_further) integral_ = integral_candidate;
      break;
    }
  }
  last_measured_ = measured;
  last_error_ = error;
  last_output_ = saturated;
  t.integral = integral_;
  t.feedback = feedback;
  t.output = saturated;
  return t;
}

std::complex<double> pidFrequencyResponse(const PidParameters& parameters, double frequency_hz) {
  const PidGains& g = parameters.gains;
  const double ts = parameters.sample_period;
  const std::complex<double> z = std::polar(1.0, 2.0 * M_PI * frequency_hz * ts);
  const std::complex<double> zinv = 1.0 / z;
  std::complex<double> c = g.kp + g.ki * ts * z / (z - 1.0) +
                           g.kd * (1.0 - zinv) / (g.derivative_filter_time + ts - g.derivative_filter_time * zinv);
  for (int i = 0; i < kMaxNotches; ++i) {
    if (!parameters.notch_enabled[i]) continue;
    const BiquadCoefficients& n = parameters.notch[i];
    c *= (n.b0 + n.b1 * zinv + n.b2 * zinv * zinv) / (1.0 + n.a1 * zinv + n.a2 * zinv * zinv);
  }
  return c;
}

}  // namespace xystage_control
