// Inversion-based feedforward, Eqs. (39)-(42), computed off-line from the nominal identified plant.
//
// Why harmonic inversion and not a causal inverse: Gxx (Eq. 37) has a complex pair of right-half-plane
// zeros (s = 4.73e4 +- 7.55e4 j) and Gyy (Eq. 38) a real one and a complex pair (s = 2.80e4, 2.29e4 +- 4.45e4 j),
// so 1/G(s) has unstable poles and a causal filter 1/G would diverge. For a periodic reference the steady-state
// inverse needs no filter at all: each harmonic A sin(w t + theta) of the path maps to
// A / |G(jw)| sin(w t + theta - angle G(jw)), which is bounded whatever the zeros (Eqs. 40, 42; for a circle
// Eq. 40 on each axis with the 90 deg shift). A constant or a step level a maps to a / G(0). Both are exact
// in steady state; the transients at the start of a periodic motion and at the edges of a step are left to
// the feedback and excluded from the metrics by the settling window. Shapes that are neither (the PATH and RASTER
// goals: any known path) use the non-causal inverse of path_inversion.h: the DFT of the whole path, extended into a
// periodic signal, divided by the same G(e^{j w Ts}) and band-limited at max_harmonic_frequency, with 10 ms of
// preview and post-view rest; on a periodic path it gives these same voltages (within 1e-3 V, tested).
//
// The inverse uses the frequency response of the ZOH-discretised nominal plant, G(e^{j w Ts}), which is what
// maps the sampled command onto the sampled position exactly (it differs from G(jw) by the half-sample hold
// delay: 0.09 deg at 10 Hz, 9 deg at 1 kHz).
#pragma once

#include <complex>
#include <vector>

#include "xystage_driver/linear_plant.h"

namespace xystage_control {

/// p(t) = offset + sum_k amplitude_k sin(2 pi frequency_k t + phase_k).
struct HarmonicTerm {
  double frequency = 0.0;  ///< Hz
  double amplitude = 0.0;  ///< of the signal (m for positions, V for inputs)
  double phase = 0.0;      ///< rad
};

struct PeriodicSignal {
  double offset = 0.0;
  std::vector<HarmonicTerm> terms;
  double evaluate(double time) const;
};

/// Fourier series of the triangle offset + amplitude * tri(2 pi f t) with `odd_harmonics` terms k = 1, 3, ...,
/// 2 odd_harmonics - 1, Eq. (41): A_k = 8 amplitude / pi^2 (-1)^((k-1)/2) / k^2. (The paper prints the factor
/// as 2A 8/pi^2; with A the amplitude of the triangle that would double it, and its own Eq. (41) only sums to a
/// triangle of amplitude A with 8/pi^2.)
PeriodicSignal triangleSeries(double offset, double amplitude, double frequency, int odd_harmonics);

/// Unit triangle wave with period 2 pi: 0 at 0, +1 at pi/2, -1 at 3 pi/2 (same phase as sin).
double unitTriangle(double phase);

class InverseModel {
 public:
  /// `plant` in m/V (config/plant.yaml), discretised with a zero-order hold at `sample_period`.
  InverseModel(const xystage_driver::TransferFunction& plant, double sample_period);

  double dcGain() const { return dc_gain_; }  ///< m/V, G(0)
  /// G(e^{j 2 pi f Ts}) of the discretised nominal plant.
  std::complex<double> response(double frequency_hz) const;
  /// a / G(0): the input that holds the position a in steady state.
  double staticInput(double position) const { return position / dc_gain_; }
  /// Eqs. (40)/(42): every harmonic divided by |G| and advanced by -angle G; the offset by G(0).
  PeriodicSignal invert(const PeriodicSignal& position) const;

  const xystage_driver::DiscreteStateSpace& discretePlant() const { return plant_; }

 private:
  xystage_driver::DiscreteStateSpace plant_;
  double sample_period_;
  double dc_gain_;
};

}  // namespace xystage_control
