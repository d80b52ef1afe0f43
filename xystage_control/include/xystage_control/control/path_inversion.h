// Feedforward for any known path: a non-causal inverse of the nominal plant, computed off-line over the whole
// sampled path (the frequency-domain form of stable inversion).
//
// Method. The path p[0..N-1] (m, at Ts) is extended into one period of a periodic signal: a rest at p[N-1] for
// `guard` s, a quintic return from p[N-1] to p[0] (zero velocity and acceleration at both ends), and a rest at p[0]
// for `guard` s that wraps round to before the path's first sample; the period is rounded up to a length with only
// the factors 2, 3, 5 (the FFT's fast sizes) by lengthening the return. Its DFT is divided bin by bin by the
// ZOH-discretised nominal plant G(e^{j w Ts}) (InverseModel::response; bin 0 by G(0)), weighted by a band limit
// W(f) = 1 below 0.8 f_max, a raised-cosine roll-off to 0 at f_max and 0 above (f_max = max_harmonic_frequency,
// 2 kHz by default: the identified model's range), and transformed back. Because the inverse is computed for a
// periodic signal, the right-half-plane zeros (unstable poles of 1/G) are no obstacle: they make the input
// anticipate the motion (anti-causal part) instead of diverging. The zeros are fast (|s| > 2e4 rad/s), so the
// anticipation lasts well under a millisecond, and the band limit's kernel spreads the input over about 1 / (0.2
// f_max) = 2.5 ms; a path that starts and ends at rest therefore needs a preview and a post-view of rest of a few
// ms for its input to start and end at the static value a / G(0): the PATH and RASTER shapes use 10 ms each
// (TrajectorySettings::path_preview / path_postview).
//
// For a periodic path the result is the steady-state harmonic inverse of Eqs. (40)/(42) (feedforward.h): the
// built-in SINE, TRIANGLE and CIRCLE inputs are reproduced within 1e-3 V away from the edges (test_path.cpp).
#pragma once

#include <vector>

#include "xystage_control/control/feedforward.h"

namespace xystage_control {

struct PathInversionSettings {
  double max_harmonic_frequency = 2000.0;  ///< Hz, nothing above is inverted; full weight below 0.8 of it
  double guard = 0.01;                     ///< s of rest at each end value inside the periodic extension
  double return_speed = 5e-4;              ///< m/s, average speed of the return segment (at least 0.05 s)
};

/// Input (V) that drives the nominal plant along `path` (m, one value per Ts), band-limited as above.
std::vector<double> invertPath(const InverseModel& model, const std::vector<double>& path, double sample_period,
                               const PathInversionSettings& settings = PathInversionSettings{});

/// The smallest n' >= n whose prime factors are 2, 3 and 5.
std::size_t fastFftLength(std::size_t n);

}  // namespace xystage_control
