#include "xystage_driver/plant_effects.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

#include "xystage_params/config_error.h"

namespace xystage_driver {

std::vector<std::complex<double>> polynomialRoots(const std::vector<double>& coefficients) {
  if (coefficients.empty() || coefficients.front() == 0.0) {
    throw std::invalid_argument("polynomialRoots: leading coefficient must be non-zero");
  }
  const int n = static_cast<int>(coefficients.size()) - 1;
  std::vector<std::complex<double>> roots;
  if (n == 0) return roots;
  const double lead = coefficients.front();
  // Trailing zero coefficients are roots at the origin; strip them before normalising.
  int trailing = 0;
  while (trailing < n && coefficients[n - trailing] == 0.0) ++trailing;
  roots.assign(trailing, 0.0);
  const int m = n - trailing;
  if (m == 0) return roots;
  const double w = std::pow(std::abs(coefficients[m] / lead), 1.0 / m);
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(m, m);
  for (int i = 0; i + 1 < m; ++i) companion(i + 1, i) = 1.0;
  for (int k = 1; k <= m; ++k) companion(0, k - 1) = -coefficients[k] / (lead * std::pow(w, k));
  Eigen::EigenSolver<Eigen::MatrixXd> solver(companion, false);
  for (int i = 0; i < m; ++i) roots.push_back(solver.eigenvalues()(i) * w);
  return roots;
}

void requireStablePlant(const TransferFunction& plant) {
  for (const std::complex<double>& p : polynomialRoots(plant.denominator())) {
    if (!(p.real() < 0.0)) {
      char text[160];
      std::snprintf(text, sizeof(text),
                    "has a pole at s = %.6g %+.6gj rad/s: the plant must be stable (every pole Re < 0)", p.real(),
                    p.imag());
      throw xystage_params::ConfigError("denominator", text);
    }
  }
}

std::vector<double> polynomialFromRoots(const std::vector<std::complex<double>>& roots, double lead) {
  std::vector<std::complex<double>> p{lead};
  for (const auto& r : roots) {
    std::vector<std::complex<double>> next(p.size() + 1, 0.0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      next[i] += p[i];
      next[i + 1] -= p[i] * r;
    }
    p.swap(next);
  }
  std::vector<double> real(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) real[i] = p[i].real();
  return real;
}

namespace {

double drawRelativeChange(double bound, std::mt19937_64& random) {
  std::uniform_real_distribution<double> magnitude(0.5, 1.0);
  std::bernoulli_distribution negative(0.5);
  const double m = magnitude(random) * bound;
  return negative(random) ? -m : m;
}

// Scale every root's magnitude by (1 + change), conjugate pairs by the same change.
std::vector<std::complex<double>> scaleRoots(std::vector<std::complex<double>> roots, double bound,
                                             std::mt19937_64& random) {
  const double kPairTolerance = 1e-9;
  std::vector<bool> done(roots.size(), false);
  for (std::size_t i = 0; i < roots.size(); ++i) {
    if (done[i]) continue;
    const double factor = 1.0 + drawRelativeChange(bound, random);
    done[i] = true;
    if (std::abs(roots[i].imag()) > kPairTolerance * std::abs(roots[i])) {
      // Find the conjugate partner and give it the same factor.
      std::size_t best = i;
      double best_distance = INFINITY;
      for (std::size_t j = i + 1; j < roots.size(); ++j) {
        if (done[j]) continue;
        const double d = std::abs(roots[j] - std::conj(roots[i]));
        if (d < best_distance) best_distance = d, best = j;
      }
      if (best != i) {
        roots[best] = std::conj(roots[i]) * factor;
        done[best] = true;
      }
    }
    roots[i] *= factor;
  }
  return roots;
}

}  // namespace

TransferFunction perturbTransferFunction(const TransferFunction& nominal, const MismatchConfig& config,
                                         std::mt19937_64& random) {
  if (!config.enabled) return nominal;
  if (config.dc_gain < 0.0 || config.pole_shift < 0.0 || config.zero_shift < 0.0 || config.dc_gain >= 1.0 ||
      config.pole_shift >= 1.0 || config.zero_shift >= 1.0) {
    throw std::invalid_argument("mismatch: dc_gain, pole_shift and zero_shift must be in [0, 1)");
  }
  // The numerator is stored padded to the denominator's length; strip its leading zeros.
  std::vector<double> num = nominal.numerator();
  while (num.size() > 1 && num.front() == 0.0) num.erase(num.begin());
  const std::vector<double>& den = nominal.denominator();
  const std::vector<std::complex<double>> poles = scaleRoots(polynomialRoots(den), config.pole_shift, random);
  const std::vector<std::complex<double>> zeros = scaleRoots(polynomialRoots(num), config.zero_shift, random);
  std::vector<double> new_den = polynomialFromRoots(poles, den.front());
  std::vector<double> new_num = polynomialFromRoots(zeros, num.front());
  const double gain_change = drawRelativeChange(config.dc_gain, random);
  const double target_dc = nominal.dcGain() * (1.0 + gain_change);
  const double current_dc = new_num.back() / new_den.back();
  for (double& c : new_num) c *= target_dc / current_dc;
  return TransferFunction(new_num, new_den);
}

// ---------------------------------------------------------------------------------------------------
HysteresisOperator::HysteresisOperator(double loop_width, int operators, double u_min, double u_max)
    : loop_width_(loop_width), n_(operators), u_min_(u_min) {
  if (!(loop_width >= 0.0 && loop_width < 1.0 / 3.0)) {
    throw std::invalid_argument("hysteresis.loop_width must be in [0, 1/3), got " + std::to_string(loop_width));
  }
  if (operators < 1 || operators > kMaxOperators) {
    throw std::invalid_argument("hysteresis.operators must be in 1.." + std::to_string(kMaxOperators) + ", got " +
                                std::to_string(operators));
  }
  if (!(u_max > u_min)) throw std::invalid_argument("hysteresis: voltage range is empty");
  const double range = u_max - u_min;
  const double r_max = range / 4.0;
  a0_ = 1.0 - loop_width * (range / r_max - 1.0);
  weight_ = loop_width * range / (r_max * n_);
  offset_ = loop_width * range / 2.0;
  for (int i = 0; i < n_; ++i) threshold_[i] = (i + 0.5) * r_max / n_;
  reset();
}

void HysteresisOperator::reset() noexcept {
  // The state after descending from the top of the range to u_min: play output = threshold.
  for (int i = 0; i < n_; ++i) state_[i] = threshold_[i];
}

double HysteresisOperator::apply(double u) noexcept {
  const double x = u - u_min_;
  double sum = 0.0;
  for (int i = 0; i < n_; ++i) {
    state_[i] = std::min(x + threshold_[i], std::max(x - threshold_[i], state_[i]));
    sum += state_[i];
  }
  return a0_ * x + weight_ * sum - offset_ + u_min_;
}

// ---------------------------------------------------------------------------------------------------
CreepOperator::CreepOperator(double per_decade, double tau_min, double tau_max, double reference_time, double period) {
  if (!(per_decade >= 0.0) || !std::isfinite(per_decade)) throw std::invalid_argument("creep.per_decade must be >= 0");
  if (!(tau_min > 0.0)) throw std::invalid_argument("creep.tau_min must be > 0 s");
  if (!(tau_max >= tau_min) || !std::isfinite(tau_max))
    throw std::invalid_argument("creep.tau_max must be >= creep.tau_min");
  if (!(reference_time > 0.0)) throw std::invalid_argument("creep.reference_time must be > 0 s");
  if (!(period > 0.0)) throw std::invalid_argument("creep: sample period must be > 0 s");
  const double half_decade = std::sqrt(10.0);
  for (double tau = tau_min; tau <= tau_max * (1.0 + 1e-9); tau *= half_decade) {
    if (n_ == kMaxLags) throw std::invalid_argument("creep: tau_max / tau_min spans too many decades");
    tau_[n_] = tau;
    decay_[n_] = std::exp(-period / tau);
    ++n_;
  }
  g_ = per_decade / 2.0;
  double k = 0.0;
  for (int i = 0; i < n_; ++i) k += 1.0 - std::exp(-reference_time / tau_[i]);
  direct_ = 1.0 - g_ * k;
  settle(0.0);
}

void CreepOperator::settle(double v) noexcept {
  for (int i = 0; i < n_; ++i) state_[i] = v;
}

double CreepOperator::apply(double v) noexcept {
  double sum = 0.0;
  for (int i = 0; i < n_; ++i) {
    sum += state_[i];
    state_[i] = decay_[i] * state_[i] + (1.0 - decay_[i]) * v;
  }
  return direct_ * v + g_ * sum;
}

double CreepOperator::unitStepResponse(double t) const {
  double sum = 0.0;
  for (int i = 0; i < n_; ++i) sum += 1.0 - std::exp(-t / tau_[i]);
  return direct_ + g_ * sum;
}

// ---------------------------------------------------------------------------------------------------
Quantiser::Quantiser(int bits, double min, double max) : min_(min), max_(max) {
  if (bits < 1 || bits > 31)
    throw std::invalid_argument("quantiser: bits must be in 1..31, got " + std::to_string(bits));
  if (!(max > min)) throw std::invalid_argument("quantiser: range is empty");
  levels_ = (1u << bits);
  step_ = (max - min) / static_cast<double>(levels_ - 1);
}

std::uint32_t Quantiser::code(double x) const noexcept {
  if (!(x > min_)) return 0;  // also maps NaN to 0, like a converter would give some code
  if (x >= max_) return levels_ - 1;
  return static_cast<std::uint32_t>(std::lround((x - min_) / step_));
}

double Quantiser::apply(double x) const noexcept {
  if (std::isnan(x)) return x;  // let the safety layer see it
  return min_ + step_ * code(x);
}

}  // namespace xystage_driver
