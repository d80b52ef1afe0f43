#include "xystage_control/trajectory/excitation.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "xystage_params/config_error.h"

namespace xystage_control::identification {

using xystage_params::require;
using xystage_params::requireRelated;

namespace {

constexpr double kMaxSamples = 1e7;
constexpr int kCrestIterations = 60;
constexpr double kSweepTaper = 0.1;  // fraction of the sweep ramped in and out

double peakOf(const std::vector<double>& x) {
  double p = 0.0;
  for (double v : x) p = std::max(p, std::abs(v));
  return p;
}

double rmsOf(const std::vector<double>& x) {
  double s = 0.0;
  for (double v : x) s += v * v;
  return std::sqrt(s / static_cast<double>(x.size()));
}

/// Mean removed, then scaled so that the peak is `amplitude`.
void normalise(std::vector<double>& x, double amplitude) {
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
  for (double& v : x) v -= mean;
  const double p = peakOf(x);
  if (p > 0.0)
    for (double& v : x) v *= amplitude / p;
}

/// sum_i cos(2 pi bins_i n / N + phases_i) over one period, from a table of cos(2 pi m / N) (exact bins).
std::vector<double> synthesise(const std::vector<std::size_t>& bins, const std::vector<double>& phases,
                               const std::vector<double>& cos_table, const std::vector<double>& sin_table) {
  const std::size_t n = cos_table.size();
  std::vector<double> x(n, 0.0);
  for (std::size_t i = 0; i < bins.size(); ++i) {
    const double c = std::cos(phases[i]), s = std::sin(phases[i]);
    std::size_t m = 0;
    for (std::size_t t = 0; t < n; ++t) {
      x[t] += c * cos_table[m] - s * sin_table[m];  // cos(w t + phi)
      m += bins[i];
      if (m >= n) m %= n;
    }
  }
  return x;
}

/// Phases of x at the bins (DFT of one period).
std::vector<double> phasesAt(const std::vector<double>& x, const std::vector<std::size_t>& bins,
                             const std::vector<double>& cos_table, const std::vector<double>& sin_table) {
  const std::size_t n = x.size();
  std::vector<double> phases(bins.size());
  for (std::size_t i = 0; i < bins.size(); ++i) {
    double re = 0.0, im = 0.0;
    std::size_t m = 0;
    for (std::size_t t = 0; t < n; ++t) {
      re += x[t] * cos_table[m];
      im += x[t] * sin_table[m];
      m += bins[i];
      if (m >= n) m %= n;
    }
    phases[i] = std::atan2(-im, re);  // x = cos(w t + phi): sum x cos = (N/2) cos phi, sum x sin = -(N/2) sin phi
  }
  return phases;
}

Excitation multisine(const ExcitationSpec& s, std::size_t n) {
  Excitation e;
  e.period_samples = n;
  e.excited_bins = logSpacedBins(s.f_min, s.f_max, 1.0 / (static_cast<double>(n) * s.sample_period), s.lines_per_decade);
  const std::size_t k = e.excited_bins.size();
  std::vector<double> cos_table(n), sin_table(n);
  for (std::size_t t = 0; t < n; ++t) {
    cos_table[t] = std::cos(2 * M_PI * static_cast<double>(t) / static_cast<double>(n));
    sin_table[t] = std::sin(2 * M_PI * static_cast<double>(t) / static_cast<double>(n));
  }
  // Schroeder phases for equal amplitudes: phi_i = -pi i (i - 1) / K.
  std::vector<double> phases(k);
  for (std::size_t i = 0; i < k; ++i) phases[i] = -M_PI * static_cast<double>(i) * static_cast<double>(i + 1) / k;
  std::vector<double> x = synthesise(e.excited_bins, phases, cos_table, sin_table);
  double best_cf = peakOf(x) / rmsOf(x);
  if (s.crest_factor > 0.0) {
    // Clip at the target crest factor, keep only the phases of the clipped signal at the excited bins (the
    // amplitudes stay equal: the spectrum is what the estimator needs), resynthesise; keep the best.
    std::vector<double> trial = x;
    for (int it = 0; it < kCrestIterations && best_cf > s.crest_factor; ++it) {
      const double level = s.crest_factor * rmsOf(trial);
      for (double& v : trial) v = std::clamp(v, -level, level);
      phases = phasesAt(trial, e.excited_bins, cos_table, sin_table);
      trial = synthesise(e.excited_bins, phases, cos_table, sin_table);
      const double cf = peakOf(trial) / rmsOf(trial);
      if (cf < best_cf) {
        best_cf = cf;
        x = trial;
      }
    }
  }
  const double scale = s.amplitude / peakOf(x);
  for (double& v : x) v *= scale;
  e.crest_factor = best_cf;
  e.samples = std::move(x);
  return e;
}

Excitation square(const ExcitationSpec& s, std::size_t n) {
  Excitation e;
  e.period_samples = n;
  e.samples.assign(n, 0.0);
  for (std::size_t t = 0; t < n / 2; ++t) e.samples[t] = s.amplitude;
  for (std::size_t t = n - n / 2; t < n; ++t) e.samples[t] = -s.amplitude;
  const double df = 1.0 / (static_cast<double>(n) * s.sample_period);
  for (std::size_t k = 1; k < (n + 1) / 2; k += 2) {  // odd harmonics only (half-wave symmetry)
    const double f = static_cast<double>(k) * df;
    if (f >= s.f_min * (1 - 1e-9) && f <= s.f_max * (1 + 1e-9)) e.excited_bins.push_back(k);
  }
  e.crest_factor = peakOf(e.samples) / rmsOf(e.samples);
  return e;
}

Excitation sweptSine(const ExcitationSpec& s, std::size_t n) {
  Excitation e;
  e.period_samples = n;
  e.samples.resize(n);
  const double duration = static_cast<double>(n) * s.sample_period;
  const double rate = std::log(s.f_max / s.f_min) / duration;  // f(t) = f_min e^{rate t}
  for (std::size_t t = 0; t < n; ++t) {
    const double time = static_cast<double>(t) * s.sample_period;
    const double phase = 2 * M_PI * s.f_min * (std::exp(rate * time) - 1.0) / rate;
    const double u = time / duration;
    double w = 1.0;
    if (u < kSweepTaper) w = 0.5 * (1 - std::cos(M_PI * u / kSweepTaper));
    if (u > 1 - kSweepTaper) w = 0.5 * (1 - std::cos(M_PI * (1 - u) / kSweepTaper));
    e.samples[t] = w * std::sin(phase);
  }
  normalise(e.samples, s.amplitude);
  e.crest_factor = peakOf(e.samples) / rmsOf(e.samples);
  return e;
}

Excitation prbs(const ExcitationSpec& s, std::size_t n) {
  Excitation e;
  e.period_samples = n;
  const double clock = s.prbs_clock > 0.0 ? s.prbs_clock : std::min(2.5 * s.f_max, 1.0 / s.sample_period);
  const auto hold = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(1.0 / (clock * s.sample_period))));
  const std::size_t chips = (n + hold - 1) / hold;
  std::vector<double> chip(chips);
  for (std::size_t i = 0; i < chips; ++i) chip[i] = i % 2 == 0 ? 1.0 : -1.0;
  std::mt19937 random(s.seed);
  std::shuffle(chip.begin(), chip.end(), random);
  e.samples.resize(n);
  for (std::size_t t = 0; t < n; ++t) e.samples[t] = chip[t / hold];
  normalise(e.samples, s.amplitude);
  e.crest_factor = peakOf(e.samples) / rmsOf(e.samples);
  return e;
}

Excitation triangle(const ExcitationSpec& s, std::size_t n) {
  Excitation e;
  e.period_samples = n;
  e.samples.resize(n);
  for (std::size_t t = 0; t < n; ++t) {
    const double p = static_cast<double>(t) / static_cast<double>(n);  // phase in periods, 0..1
    const double tri = p < 0.25 ? 4.0 * p : (p < 0.75 ? 2.0 - 4.0 * p : 4.0 * p - 4.0);
    e.samples[t] = s.amplitude * tri;
  }
  e.crest_factor = peakOf(e.samples) / rmsOf(e.samples);
  return e;
}

}  // namespace

const char* excitationKindName(ExcitationKind kind) {
  switch (kind) {
    case ExcitationKind::kSquare: return "square";
    case ExcitationKind::kSweptSine: return "swept_sine";
    case ExcitationKind::kMultisine: return "multisine";
    case ExcitationKind::kPrbs: return "prbs";
    case ExcitationKind::kTriangle: return "triangle";
  }
  return "unknown";
}

bool excitationKindFromName(const std::string& name, ExcitationKind* kind) {
  for (ExcitationKind k :
       {ExcitationKind::kSquare, ExcitationKind::kSweptSine, ExcitationKind::kMultisine, ExcitationKind::kPrbs,
        ExcitationKind::kTriangle}) {
    if (name == excitationKindName(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

std::vector<std::size_t> logSpacedBins(double f_min, double f_max, double df, int lines_per_decade) {
  std::vector<std::size_t> bins;
  const auto kmin = static_cast<std::size_t>(std::max(1.0, std::ceil(f_min / df - 1e-9)));
  const auto kmax = static_cast<std::size_t>(std::floor(f_max / df + 1e-9));
  if (kmax < kmin || lines_per_decade < 1) return bins;
  const double ratio = std::pow(10.0, 1.0 / lines_per_decade);
  for (double k = static_cast<double>(kmin); k <= static_cast<double>(kmax) * (1 + 1e-12); k *= ratio) {
    const auto b = static_cast<std::size_t>(std::llround(k));
    if (b >= kmin && b <= kmax && (bins.empty() || b > bins.back())) bins.push_back(b);
    if (static_cast<double>(bins.back()) > k) k = static_cast<double>(bins.back());
  }
  if (bins.back() != kmax) bins.push_back(kmax);
  return bins;
}

std::size_t ExcitationSpec::periodSamples() const {
  if (!(sample_period > 0.0) || !std::isfinite(period / sample_period)) return 0;
  return static_cast<std::size_t>(std::max(0.0, std::round(period / sample_period)));
}

void ExcitationSpec::validate() const {
  require(std::isfinite(sample_period) && sample_period > 0.0, "sample_period", "must be > 0 s");
  require(std::isfinite(amplitude) && amplitude > 0.0, "amplitude", "must be > 0");
  if (kind != ExcitationKind::kTriangle) {  // a triangle has no band
    require(std::isfinite(f_min) && f_min > 0.0, "f_min", "must be > 0 Hz");
    require(std::isfinite(f_max) && f_max > f_min, "f_max", "must be above f_min");
    const double nyquist = 0.5 / sample_period;
    requireRelated(f_max < nyquist, {"f_max", "sample_period"},
                   "f_max " + std::to_string(f_max) + " Hz must be below Nyquist " + std::to_string(nyquist) + " Hz");
  }
  require(std::isfinite(period) && period > 0.0, "period", "must be > 0 s");
  const double samples = period / sample_period;
  requireRelated(std::abs(samples - std::round(samples)) < 1e-6 * std::max(1.0, samples) && samples >= 8.0,
                 {"period", "sample_period"}, "must be a whole number of at least 8 samples");
  if (kind == ExcitationKind::kMultisine || kind == ExcitationKind::kSquare) {
    requireRelated(f_max * period >= 1.0, {"f_max", "period"},
                   "the band must hold at least one DFT bin of the period (f_max >= 1 / period)");
    const double first = std::ceil(f_min * period - 1e-9);
    requireRelated(first <= std::floor(f_max * period + 1e-9), {"f_min", "f_max", "period"},
                   "no DFT bin k / period lies in [f_min, f_max]");
  }
  require(periods >= 1, "periods", "must be >= 1");
  requireRelated(transient_periods >= 0 && transient_periods < periods, {"transient_periods", "periods"},
                 "must be >= 0 and below periods");
  require(std::isfinite(crest_factor) && (crest_factor == 0.0 || crest_factor >= 1.0), "crest_factor",
          "must be 0 (Schroeder phases only) or >= 1");
  require(lines_per_decade >= 1, "lines_per_decade", "must be >= 1");
  requireRelated(std::isfinite(prbs_clock) && prbs_clock >= 0.0 && prbs_clock * sample_period <= 1.0 + 1e-12,
                 {"prbs_clock", "sample_period"}, "must be 0 (2.5 f_max) or in (0, 1 / sample_period] Hz");
  requireRelated(samples * periods <= kMaxSamples, {"period", "periods"},
                 "more than 1e7 samples (500 s at 20 kHz) in all");
}

Excitation generateExcitation(const ExcitationSpec& spec) {
  spec.validate();
  const std::size_t n = spec.periodSamples();
  Excitation e;
  switch (spec.kind) {
    case ExcitationKind::kSquare: e = square(spec, n); break;
    case ExcitationKind::kSweptSine: e = sweptSine(spec, n); break;
    case ExcitationKind::kMultisine: e = multisine(spec, n); break;
    case ExcitationKind::kPrbs: e = prbs(spec, n); break;
    case ExcitationKind::kTriangle: e = triangle(spec, n); break;
  }
  const double df = 1.0 / (static_cast<double>(n) * spec.sample_period);
  for (std::size_t b : e.excited_bins) e.excited_frequencies.push_back(static_cast<double>(b) * df);
  // Repeat the period.
  e.samples.reserve(n * static_cast<std::size_t>(spec.periods));
  for (int p = 1; p < spec.periods; ++p) e.samples.insert(e.samples.end(), e.samples.begin(), e.samples.begin() + n);
  return e;
}

}  // namespace xystage_control::identification
