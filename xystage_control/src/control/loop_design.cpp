#include "xystage_control/control/loop_design.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/LU>

namespace xystage_control {

using xystage_driver::DiscreteStateSpace;

std::complex<double> discreteFrequencyResponse(const DiscreteStateSpace& plant, double frequency_hz,
                                               double sample_period) {
  const int n = plant.order();
  const std::complex<double> z = std::polar(1.0, 2.0 * M_PI * frequency_hz * sample_period);
  if (n == 0) return plant.d();
  Eigen::MatrixXcd m = -Eigen::MatrixXd(plant.a()).cast<std::complex<double>>();
  m.diagonal().array() += z;
  const Eigen::VectorXcd x = m.partialPivLu().solve(Eigen::VectorXd(plant.b()).cast<std::complex<double>>());
  return (Eigen::RowVectorXd(plant.c()).cast<std::complex<double>>() * x)(0) + plant.d();
}

namespace {

double phaseDeg(std::complex<double> v) {
  return std::arg(v) * 180.0 / M_PI;
}

}  // namespace

LoopMargins computeMargins(const PidParameters& controller, const DiscreteStateSpace& plant, double sample_period) {
  const double f_min = 0.1, f_max = 0.4999 / sample_period;
  const int points = 20000;
  auto loop = [&](double f) {
    return pidFrequencyResponse(controller, f) * discreteFrequencyResponse(plant, f, sample_period);
  };
  LoopMargins m;
  m.phase_margin = std::numeric_limits<double>::infinity();
  m.gain_margin = std::numeric_limits<double>::infinity();
  double prev_f = f_min;
  std::complex<double> prev = loop(f_min);
  const double ratio = std::pow(f_max / f_min, 1.0 / (points - 1));
  for (int i = 1; i < points; ++i) {
    const double f = f_min * std::pow(ratio, i);
    const std::complex<double> l = loop(f);
    m.peak_sensitivity = std::max(m.peak_sensitivity, 1.0 / std::abs(1.0 + l));
    // Gain crossing: |L| passes 1.
    if ((std::abs(prev) - 1.0) * (std::abs(l) - 1.0) <= 0.0 && std::abs(prev) != std::abs(l)) {
      double lo = prev_f, hi = f;
      const bool falling = std::abs(prev) > std::abs(l);
      for (int k = 0; k < 60; ++k) {
        const double mid = std::sqrt(lo * hi);
        ((std::abs(loop(mid)) > 1.0) == falling ? lo : hi) = mid;
      }
      const double fc = std::sqrt(lo * hi);
      const double pm = 180.0 - std::abs(phaseDeg(loop(fc)));
      if (m.gain_crossings == 0) m.crossover_frequency = fc;
      ++m.gain_crossings;
      m.phase_margin = std::min(m.phase_margin, pm);
    }
    // Phase crossing of -180 deg: the imaginary part changes sign with a negative real part.
    if (prev.imag() * l.imag() <= 0.0 && (prev.real() < 0.0 || l.real() < 0.0) && prev.imag() != l.imag()) {
      double lo = prev_f, hi = f;
      const bool prev_positive = prev.imag() > 0.0;
      for (int k = 0; k < 60; ++k) {
        const double mid = std::sqrt(lo * hi);
        ((loop(mid).imag() > 0.0) == prev_positive ? lo : hi) = mid;
      }
      const double fp = std::sqrt(lo * hi);
      const std::complex<double> lp = loop(fp);
      if (lp.real() < 0.0) {
        const double gm = -20.0 * std::log10(std::abs(lp));
        if (gm < m.gain_margin) {
          m.gain_margin = gm;
          m.phase_crossover_frequency = fp;
        }
      }
    }
    prev = l;
    prev_f = f;
  }
  return m;
}

PidGains designPi(const DiscreteStateSpace& plant, double crossover_hz, double integral_ratio, double sample_period,
                  const PidGains& limits_and_filters) {
  if (!(crossover_hz > 0.0) || crossover_hz >= 0.5 / sample_period) {
    throw std::invalid_argument("designPi: crossover must be in (0, Nyquist)");
  }
  if (!(integral_ratio > 0.0)) throw std::invalid_argument("designPi: integral_ratio must be > 0");
  PidGains g = limits_and_filters;
  const double wc = 2.0 * M_PI * crossover_hz;
  const double wi = wc / integral_ratio;
  // |C(j wc)| = Kp |1 + wi / (j wc)| = Kp sqrt(1 + 1/ratio^2); the notches are part of C as well.
  g.kp = 1.0;
  g.ki = wi;
  g.kd = 0.0;
  const PidParameters unit = PidParameters::make(g, sample_period);
  const double magnitude = std::abs(pidFrequencyResponse(unit, crossover_hz) *
                                    discreteFrequencyResponse(plant, crossover_hz, sample_period));
  g.kp = 1.0 / magnitude;
  g.ki = g.kp * wi;
  return g;
}

PidGains designPiForPhaseMargin(const DiscreteStateSpace& plant, double crossover_hz, double phase_margin_deg,
                                double sample_period, const PidGains& limits_and_filters, double* ratio) {
  // Phase margin at the crossover as a function of the ratio w_c / w_i; it grows with the ratio (the PI zero
  // moves down, its lag at w_c shrinks), so bisect on log(ratio).
  auto marginAt = [&](double r) {
    const PidGains g = designPi(plant, crossover_hz, r, sample_period, limits_and_filters);
    const std::complex<double> l = pidFrequencyResponse(PidParameters::make(g, sample_period), crossover_hz) *
                                   discreteFrequencyResponse(plant, crossover_hz, sample_period);
    return 180.0 - std::abs(std::arg(l) * 180.0 / M_PI);
  };
  double lo = 0.5, hi = 1000.0;
  if (marginAt(hi) < phase_margin_deg) {
    throw std::invalid_argument("designPiForPhaseMargin: the plant leaves less than " +
                                std::to_string(phase_margin_deg) + " deg of phase margin at " +
                                std::to_string(crossover_hz) + " Hz even without integral action");
  }
  if (marginAt(lo) >= phase_margin_deg) hi = lo;
  for (int i = 0; i < 60 && hi > lo; ++i) {
    const double mid = std::sqrt(lo * hi);
    (marginAt(mid) < phase_margin_deg ? lo : hi) = mid;
  }
  if (ratio != nullptr) *ratio = hi;
  return designPi(plant, crossover_hz, hi, sample_period, limits_and_filters);
}

std::string describeMargins(const LoopMargins& m) {
  char text[240];
  if (std::isfinite(m.gain_margin))
    std::snprintf(text, sizeof text, "phase margin %.1f deg at %.1f Hz, gain margin %.1f dB at %.0f Hz, max |S| %.2f",
                  m.phase_margin, m.crossover_frequency, m.gain_margin, m.phase_crossover_frequency, m.peak_sensitivity);
  else  // the loop's phase never reaches -180 deg on the grid: no gain makes it unstable there
    std::snprintf(text, sizeof text,
                  "phase margin %.1f deg at %.1f Hz, no phase crossover below Nyquist: gain margin unbounded, max |S| "
                  "%.2f", m.phase_margin, m.crossover_frequency, m.peak_sensitivity);
  return text;
}

std::string marginShortfall(const LoopMargins& m, const MarginRequirement& r) {
  const bool unstable = m.gain_margin < 0.0;
  if (!unstable && m.phase_margin >= r.min_phase_margin && m.gain_margin >= r.min_gain_margin) return "";
  char text[160];
  std::snprintf(text, sizeof text, " (required: phase margin >= %.0f deg, gain margin >= %.0f dB)", r.min_phase_margin,
                r.min_gain_margin);
  return (unstable ? "the closed loop on the nominal plant would be unstable: " : "too little stability margin: ") +
         describeMargins(m) + text;
}

}  // namespace xystage_control
