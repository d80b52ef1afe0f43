// The learning filter of one axis: L = alpha / P_hat and the zero-phase Q, applied by DFT (learning.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <unsupported/Eigen/FFT>

#include "xystage_control/learning/learning.h"
#include "xystage_control/control/loop_design.h"
#include "xystage_control/control/path_inversion.h"
#include "xystage_params/config_error.h"

namespace xystage_control::learning {

using xystage_params::require;

void LearningOptions::validate() const {
  require(std::isfinite(learning_gain) && learning_gain > 0.0 && learning_gain <= 1.0, "learning/learning_gain",
          "must be in (0, 1]");
  require(std::isfinite(q_bandwidth) && q_bandwidth > 0.0, "learning/q_bandwidth", "must be > 0 Hz");
  require(std::isfinite(model_uncertainty) && model_uncertainty >= 0.0, "learning/model_uncertainty",
          "must be >= 0");
  require(max_passes >= 1, "learning/max_passes", "must be >= 1");
  require(std::isfinite(stop_improvement) && stop_improvement >= 0.0 && stop_improvement < 1.0,
          "learning/stop_improvement", "must be in [0, 1)");
  require(patience >= 1, "learning/patience", "must be >= 1");
  require(std::isfinite(rollback_growth) && rollback_growth >= 0.0, "learning/rollback_growth", "must be >= 0");
  require(std::isfinite(max_correction) && max_correction > 0.0, "learning/max_correction", "must be > 0 V");
  require(std::isfinite(rest_extension) && rest_extension >= 0.0, "learning/rest_extension", "must be >= 0 s");
  require(std::isfinite(pass_pause) && pass_pause >= 0.0 && pass_pause <= 60.0, "learning/pass_pause",
          "must be in [0, 60] s");
}

namespace {

// Q: 1 up to the bandwidth, raised-cosine roll-off to 0 at 1.25 x the bandwidth (the path inversion's band limit).
double qWeight(double f, double bandwidth) {
  const double f_full = bandwidth, f_zero = 1.25 * bandwidth;
  if (f <= f_full) return 1.0;
  if (f >= f_zero) return 0.0;
  return 0.5 * (1.0 + std::cos(M_PI * (f - f_full) / (f_zero - f_full)));
}

}  // namespace

AxisLearningFilter::AxisLearningFilter(const xystage_driver::TransferFunction& plant, const PidParameters* feedback,
                                       double sample_period, const LearningOptions& options)
    : sample_period_(sample_period), options_(options) {
  if (!(sample_period > 0.0) || !std::isfinite(sample_period)) {
    throw std::invalid_argument("AxisLearningFilter: sample period must be > 0");
  }
  options.validate();
  plant_ = xystage_driver::DiscreteStateSpace::zeroOrderHold(plant, sample_period);
  if (!(std::abs(plant_.dcGain()) > 0.0) || !std::isfinite(plant_.dcGain())) {
    throw std::invalid_argument("AxisLearningFilter: the plant has no finite, non-zero DC gain");
  }
  if (feedback != nullptr) feedback_ = *feedback;
  // The robust bound on a log grid from 0.1 Hz to Nyquist (computeMargins' grid): where it reaches 1.
  const double alpha = options.learning_gain;
  const double nyquist = 0.5 / sample_period;
  const int points = 2000;
  double first_bad = 0.0, last_bad = 0.0, worst = 0.0;
  for (int i = 0; i < points; ++i) {
    const double f = 0.1 * std::pow(0.9999 * nyquist / 0.1, i / double(points - 1));
    const double b = qWeight(f, options.q_bandwidth) * (std::abs(1.0 - alpha) + alpha * options.model_uncertainty);
    bound_ = std::max(bound_, b);
    if (b >= 1.0) {
      if (first_bad == 0.0) first_bad = f;
      last_bad = f;
      worst = std::max(worst, b);
    }
  }
  if (first_bad > 0.0) {
    char text[400];
    std::snprintf(text, sizeof text,
                  "learning filter refused: |Q| (|1 - alpha| + alpha |Delta|) reaches %.3g >= 1 from %.3g Hz to %.4g "
                  "Hz (learning_gain %.3g, model_uncertainty %.3g, q_bandwidth %.4g Hz): the error could grow there",
                  worst, first_bad, last_bad, alpha, options.model_uncertainty, options.q_bandwidth);
    throw LearningRefused(text);
  }
}

double AxisLearningFilter::convergenceBound() const {
  return bound_;
}

double AxisLearningFilter::q(double frequency_hz) const {
  return qWeight(frequency_hz, options_.q_bandwidth);
}

std::complex<double> AxisLearningFilter::processSensitivity(double frequency_hz) const {
  const std::complex<double> g = discreteFrequencyResponse(plant_, frequency_hz, sample_period_);
  if (!feedback_) return g;
  return g / (1.0 + pidFrequencyResponse(*feedback_, frequency_hz) * g);
}

std::vector<double> AxisLearningFilter::update(const std::vector<double>& correction, const std::vector<double>& error,
                                               double learning_gain) const {
  const std::size_t n = error.size();
  if (correction.size() != n) {
    throw std::invalid_argument("AxisLearningFilter::update: correction has " + std::to_string(correction.size()) +
                                " samples, error " + std::to_string(n));
  }
  if (n == 0) return {};
  const std::size_t rest = static_cast<std::size_t>(std::llround(options_.rest_extension / sample_period_));
  // Whole periods: the DFT length is n itself when it is a fast FFT length (a periodic move is periodic in it), else
  // the next fast one (a circle whose frequency comes from its speed is not a whole number of samples per period:
  // the few zeros appended fall into the settling window's wrap-around); with a rest, the fast length after it.
  // At least kMinBridge of padding, even for whole periods: the correction's first period (the settling one, after
  // the approach) differs from its last, so a plain wrap-around would jump too (see the bridge below).
  constexpr double kMinBridge = 0.01;  // s
  const std::size_t m = fastFftLength(n + std::max(rest, static_cast<std::size_t>(std::llround(kMinBridge / sample_period_))));
  if (cached_length_ != m) {
    inverse_.assign(m / 2 + 1, 0.0);
    const double df = 1.0 / (m * sample_period_);
    // Bin 0: in closed loop P_hat(0) = 0 (the integrator): a constant added voltage moves nothing in steady state,
    // so the update learns no mean. Open loop: 1 / G(0).
    inverse_[0] = feedback_ ? 0.0 : 1.0 / plant_.dcGain();
    for (std::size_t k = 1; k <= m / 2; ++k) {
      const double f = k * df;
      const double w = qWeight(f, options_.q_bandwidth);
      inverse_[k] = w > 0.0 ? 1.0 / processSensitivity(f) : 0.0;
    }
    cached_length_ = m;
  }
  std::vector<double> e(m, 0.0), c(m, 0.0);
  std::copy(error.begin(), error.end(), e.begin());
  std::copy(correction.begin(), correction.end(), c.begin());
  // The correction's samples after the trajectory proper (the rest, and the wrap-around to its first sample) bridge
  // its last value to its first by a raised cosine instead of jumping to 0. (The error stays 0 there: a bridged error
  // would be a made-up slow component, which 1 / P_hat, large at low frequencies in closed loop, turns into a large
  // correction over the whole move: a PATH then learned nothing.) A jump (the correction is 0.3-0.5 V where a circle ends
  // at full speed on Y) is rounded by Q into the last samples of the move and learned there as a repeatable dip
  // (ilc_bench circle1, seed 1: Y's last 6 samples -5..-7 nm with the learned correction, none without; it made Y's
  // MTE 1.3-1.8 x X's on the circles).
  if (m > n) {
    const std::size_t gap = m - n;
    for (std::size_t j = 0; j < gap; ++j) {
      const double b = 0.5 - 0.5 * std::cos(M_PI * double(j + 1) / double(gap + 1));  // 0 -> 1 across the gap
      c[n + j] = (1.0 - b) * correction[n - 1] + b * correction[0];
    }
  }
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> se, sc;
  fft.fwd(se, e);
  fft.fwd(sc, c);
  const double df = 1.0 / (m * sample_period_);
  for (std::size_t k = 0; k <= m / 2; ++k) {
    const double w = qWeight(k * df, options_.q_bandwidth);
    const std::complex<double> v = w * (sc[k] + learning_gain * inverse_[k] * se[k]);
    sc[k] = v;
    if (k != 0 && m - k != k) sc[m - k] = std::conj(v);  // real signal: Hermitian spectrum
  }
  if (m % 2 == 0) sc[m / 2] = sc[m / 2].real();
  std::vector<double> out;
  fft.inv(out, sc);
  out.resize(n);
  return out;
}

std::array<std::optional<AxisLearningFilter>, 2> makeLearningFilters(
    const PreparedTrajectory& move, const std::array<xystage_driver::TransferFunction, 2>& plants,
    const std::array<PidParameters, 2>& gains, double sample_period, const LearningOptions& options) {
  std::array<std::optional<AxisLearningFilter>, 2> filters;
  for (int a = 0; a < 2; ++a) {
    if (!move.moving[a]) continue;
    if (move.mode[a] == ControllerMode::kFeedback) {
      throw std::invalid_argument(std::string("axis ") + (a == 0 ? "X" : "Y") +
                                  " plays FEEDBACK: the law adds no feedforward there, so a correction would not "
                                  "reach the stage; learn in FEEDFORWARD_FEEDBACK or FEEDFORWARD");
    }
    const bool closed = move.mode[a] != ControllerMode::kFeedforward;
    try {
      filters[a].emplace(plants[a], closed ? &gains[a] : nullptr, sample_period, options);
    } catch (const LearningRefused& e) {
      throw LearningRefused(std::string("axis ") + (a == 0 ? "X" : "Y") + ": " + e.what());
    }
  }
  return filters;
}

double restExtension(const PreparedTrajectory& move) {
  const bool periodic = move.shape == Shape::kSine || move.shape == Shape::kTriangle || move.shape == Shape::kCircle;
  // The builders make a periodic move's trajectory proper settling_cycles + cycles whole periods.
  return periodic && move.frequency > 0.0 ? 0.0 : 0.25;
}

}  // namespace xystage_control::learning
