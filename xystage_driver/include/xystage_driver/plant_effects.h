// The non-ideal pieces of the simulated stage, each a small ROS-free class tested on its own:
// model mismatch of a transfer function, Prandtl-Ishlinskii hysteresis, logarithmic creep and
// uniform quantisation.
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <random>
#include <vector>

#include "xystage_driver/linear_plant.h"

namespace xystage_driver {

/// Roots of a real polynomial (coefficients highest power first), via the eigenvalues of its companion
/// matrix computed in normalised variable s = w sigma (w = |a_n / a_0|^(1/n)) so that coefficients as
/// large as Eq. (37)'s stay well conditioned.
std::vector<std::complex<double>> polynomialRoots(const std::vector<double>& coefficients);
/// Real polynomial with leading coefficient `lead` and the given roots (complex ones in conjugate pairs).
std::vector<double> polynomialFromRoots(const std::vector<std::complex<double>>& roots, double lead);

/// The rule on a configured plant (nominal_plant/<axis>, the simulator's nominal): asymptotically stable,
/// every continuous-time pole with Re(p) < 0 strictly (a pole at -1e-9 rad/s passes, one at 0 or +1 rad/s
/// is refused: the loop design and the simulator assume a stable plant, an unstable one diverges to NaN).
/// Properness (deg num <= deg den) is TransferFunction's own rule. Throws xystage_params::ConfigError on
/// field "denominator" naming the offending pole in rad/s.
void requireStablePlant(const TransferFunction& plant);

/// How much the simulator's "true" plant differs from the nominal identified model. Each relative change
/// is drawn with a random sign and a magnitude uniform in [0.5, 1] x the bound, so that a mismatch is
/// never accidentally zero.
struct MismatchConfig {
  bool enabled = true;
  double dc_gain = 0.03;     ///< relative bound on the DC gain change (3 %)
  double pole_shift = 0.03;  ///< relative bound on each pole's (pair's) magnitude change
  double zero_shift = 0.05;  ///< relative bound on each zero's (pair's) magnitude change
};

/// The perturbed plant: every pole and zero scaled in magnitude (conjugate pairs together, so damping
/// ratios are kept and half-planes too), then the numerator rescaled to give DC gain
/// nominal * (1 + dc change). Deterministic for a given generator state.
TransferFunction perturbTransferFunction(const TransferFunction& nominal, const MismatchConfig& config,
                                         std::mt19937_64& random);

/// Rate-independent Prandtl-Ishlinskii hysteresis from input voltage to "effective" voltage:
///   v = a0 (u - u_min) + w sum_i play_{r_i}(u - u_min) - rho U / 2 + u_min,
/// with n play operators of thresholds r_i = (i - 1/2) R / n, R = U / 4, U = u_max - u_min. The weights
/// are chosen so that the periodic major loop between u_min and u_max has the turning points
/// (u_min, u_min) and (u_max, u_max) (unit average gain) and a maximum vertical width of rho U at mid
/// stroke: w n R = rho U and a0 = 1 - rho (U / R - 1) = 1 - 3 rho. The operators start in the state
/// reached by descending from u_max, so v(u_min) = u_min at start.
class HysteresisOperator {
 public:
  static constexpr int kMaxOperators = 64;

  HysteresisOperator() = default;
  /// Throws std::invalid_argument unless 0 <= loop_width < 1/3, 1 <= operators <= kMaxOperators and
  /// u_min < u_max.
  HysteresisOperator(double loop_width, int operators, double u_min, double u_max);

  // ---- real-time safe ----
  double apply(double u) noexcept;
  void reset() noexcept;

  double loopWidth() const { return loop_width_; }

 private:
  double loop_width_ = 0.0;
  int n_ = 0;
  double u_min_ = 0.0;
  double a0_ = 1.0;
  double weight_ = 0.0;
  double offset_ = 0.0;
  std::array<double, kMaxOperators> threshold_{};
  std::array<double, kMaxOperators> state_{};
};

/// Logarithmic creep: a step of effective voltage V gives, after the fast dynamics, an output that
/// grows by `per_decade * V` per decade of time between tau_min and tau_max, and equals V at
/// `reference_time` after the step (so the identified DC gain holds on the identification's timescale).
/// Realised as first-order lags with time constants two per decade:
///   c = (1 - g K) v + g sum_i f_i,  f_i' = (v - f_i) / tau_i,  g = per_decade / 2,
///   K = sum_i (1 - exp(-reference_time / tau_i)).
class CreepOperator {
 public:
  static constexpr int kMaxLags = 32;

  CreepOperator() = default;
  /// Throws std::invalid_argument for per_decade < 0, tau_min <= 0, tau_max < tau_min or a
  /// non-positive period / reference time, or more than kMaxLags lags.
  CreepOperator(double per_decade, double tau_min, double tau_max, double reference_time, double period);

  // ---- real-time safe ----
  /// Output for the input held over the coming period, then advance the lags.
  double apply(double v) noexcept;
  /// Settle every lag at v (the stage has rested at v for a long time).
  void settle(double v) noexcept;

  int lagCount() const { return n_; }
  /// Closed-form output at time t after a unit step applied to a settled-at-zero operator (used by tests
  /// and documentation).
  double unitStepResponse(double t) const;

 private:
  int n_ = 0;
  double g_ = 0.0;
  double direct_ = 1.0;
  std::array<double, kMaxLags> tau_{};
  std::array<double, kMaxLags> decay_{};
  std::array<double, kMaxLags> state_{};
};

/// Uniform quantiser of an ADC/DAC with `bits` bits spanning [min, max]: clamps, then rounds to the
/// nearest of 2^bits levels. step() = (max - min) / (2^bits - 1).
class Quantiser {
 public:
  Quantiser() = default;
  /// Throws std::invalid_argument for bits outside 1..31 or min >= max.
  Quantiser(int bits, double min, double max);
  // ---- real-time safe ----
  double apply(double x) const noexcept;
  /// Integer code for x (clamped).
  std::uint32_t code(double x) const noexcept;
  double step() const { return step_; }

 private:
  double min_ = 0.0;
  double max_ = 1.0;
  double step_ = 1.0;
  std::uint32_t levels_ = 2;
};

}  // namespace xystage_driver
