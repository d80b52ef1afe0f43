// Excitation signals for identifying the stage's plant: the paper's square wave (Sec. V), a
// logarithmic swept sine, a multisine on exact DFT bins of one period, and a PRBS. ROS-free, not real-time: the
// whole signal is computed before the move (the loop only indexes `samples`).
//
// Every signal is zero-mean and bounded by `amplitude` (the caller adds the bias); it repeats with period
// `period_samples`, so that a periodic estimator (estimation.h) sees no leakage at the excited bins.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace xystage_control::identification {

enum class ExcitationKind : std::uint8_t { kSquare = 0, kSweptSine = 1, kMultisine = 2, kPrbs = 3, kTriangle = 4 };

/// "square", "swept_sine", "multisine", "prbs", "triangle" (the names of the run files and the IDENTIFY goal).
const char* excitationKindName(ExcitationKind kind);
/// Inverse of excitationKindName; false for an unknown name.
bool excitationKindFromName(const std::string& name, ExcitationKind* kind);

struct ExcitationSpec {
  ExcitationKind kind = ExcitationKind::kMultisine;
  double sample_period = 5e-5;         ///< s
  double amplitude = 0.0;              ///< peak of the zero-mean signal (V open loop, m closed loop)
  double f_min = 1.0, f_max = 2000.0;  ///< Hz, band (multisine, swept sine; PRBS clock = 2.5 f_max unless prbs_clock)
  double period = 1.0;                 ///< s, one period (multisine/PRBS/square; the sweep's duration for swept sine)
  int periods = 4;                     ///< periods played
  int transient_periods = 1;           ///< leading periods left out of the estimation
  double crest_factor = 0.0;           ///< multisine: target crest factor peak/rms (0: Schroeder phases only)
  std::uint32_t seed = 1;              ///< PRBS sequence
  int lines_per_decade = 40;           ///< multisine: log-spaced lines per decade (fewer at the low end: one per bin)
  double prbs_clock = 0.0;             ///< Hz, PRBS chip rate; 0: 2.5 f_max (at most 1 / sample_period)

  /// Samples in one period: round(period / sample_period).
  std::size_t periodSamples() const;
  /// Throws xystage_params::ConfigError naming the field: sample_period > 0; amplitude > 0; 0 < f_min < f_max <
  /// Nyquist (not for a triangle); period a whole number (>= 8) of samples, >= 1 / f_min for the multisine (one bin in the band);
  /// periods >= 1, 0 <= transient_periods < periods; crest_factor 0 or >= 1; lines_per_decade >= 1;
  /// prbs_clock 0 or in (0, 1 / sample_period]; at most 1e7 samples in all.
  void validate() const;
};

struct Excitation {
  std::vector<double> samples;              ///< zero-mean, |x| <= amplitude, periods * period_samples long
  std::size_t period_samples = 0;
  std::vector<double> excited_frequencies;  ///< Hz, exact DFT bins of one period (multisine, square's odd
                                            ///< harmonics in [f_min, f_max]); empty for broadband (sweep, PRBS)
  std::vector<std::size_t> excited_bins;    ///< the same as DFT bin numbers of one period
  double crest_factor = 0.0;                ///< achieved peak / rms of one period
};

/// Distinct DFT bins k (frequency k df) in [f_min, f_max], log-spaced at `lines_per_decade` where bins allow
/// (every bin at the low end, where bins are sparser than the log grid); always ends with the last bin of the band.
/// Empty when no bin lies in the band.
std::vector<std::size_t> logSpacedBins(double f_min, double f_max, double df, int lines_per_decade);

/// Validates `spec` (ConfigError) and computes the signal. Deterministic: the same spec gives the same samples.
/// - square: +amplitude for the first half of the period, -amplitude for the second (odd period_samples: the
///   middle sample 0), the paper's identification signal;
/// - swept sine: amplitude sin(phi(t)), phi of a logarithmic sweep f_min -> f_max over `period`, tapered by
///   10 % half-cosine ramps at both ends, mean removed and rescaled to the peak; repeated `periods` times;
/// - multisine: equal-amplitude cosines on log-spaced exact bins of the period in [f_min, f_max], Schroeder
///   phases; with crest_factor > 0, up to 60 clip-and-project iterations towards it (the best kept);
/// - triangle: amplitude tri(k / period_samples), tri rising from 0 to 1 over the first quarter, down to -1 at three
///   quarters, back to 0 (so it starts at the bias, as the rest before it): the quasi-static hysteresis loop
///   (0.01 Hz over the full range); the band is not used (f_min / f_max not checked);
/// - prbs: balanced random +-amplitude chips at the chip rate (as many + as -, shuffled with `seed`), mean
///   removed and rescaled to the peak; the same chips every period.
Excitation generateExcitation(const ExcitationSpec& spec);

}  // namespace xystage_control::identification
