// Tier-1 tests of the identification excitation signals: band, period, peak, crest factor, zero
// mean and determinism, each asserted as a number.
#include <algorithm>
#include <cmath>
#include <complex>
#include <numeric>
#include <string>

#include <gtest/gtest.h>

#include "xystage_control/trajectory/excitation.h"
#include "xystage_params/config_error.h"

using namespace xystage_control::identification;

namespace {
constexpr double kTs = 5e-5;
constexpr double kExact = 1e-12;   // relative, sums of doubles
constexpr double kMeanTol = 1e-9;  // of the amplitude

ExcitationSpec spec(ExcitationKind kind) {
  ExcitationSpec s;
  s.kind = kind;
  s.sample_period = kTs;
  s.amplitude = 0.5;
  s.f_min = 1.0;
  s.f_max = 2000.0;
  s.period = 0.2;
  s.periods = 3;
  s.transient_periods = 1;
  return s;
}

double mean(const std::vector<double>& x, std::size_t begin, std::size_t end) {
  return std::accumulate(x.begin() + begin, x.begin() + end, 0.0) / static_cast<double>(end - begin);
}

double peak(const std::vector<double>& x) {
  double p = 0.0;
  for (double v : x) p = std::max(p, std::abs(v));
  return p;
}

/// |DFT| of one period at bin k, scaled to the amplitude of a sinusoid.
double lineAmplitude(const std::vector<double>& x, std::size_t n, std::size_t k) {
  std::complex<double> s = 0.0;
  for (std::size_t t = 0; t < n; ++t) s += x[t] * std::polar(1.0, -2 * M_PI * double(k * t % n) / double(n));
  return 2.0 * std::abs(s) / double(n);
}

std::string refusal(const ExcitationSpec& s) {
  try {
    s.validate();
  } catch (const xystage_params::ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Excitation, EveryKindIsZeroMeanBoundedByTheAmplitudeAndPeriodic) {
  for (ExcitationKind k :
       {ExcitationKind::kSquare, ExcitationKind::kSweptSine, ExcitationKind::kMultisine, ExcitationKind::kPrbs,
        ExcitationKind::kTriangle}) {
    const ExcitationSpec s = spec(k);
    const Excitation e = generateExcitation(s);
    const std::size_t n = e.period_samples;
    ASSERT_EQ(n, 4000u) << excitationKindName(k);
    ASSERT_EQ(e.samples.size(), 3 * n) << excitationKindName(k);
    EXPECT_NEAR(mean(e.samples, 0, n), 0.0, kMeanTol * s.amplitude) << excitationKindName(k);
    EXPECT_NEAR(peak(e.samples), s.amplitude, kExact * s.amplitude) << excitationKindName(k) << ": peak = amplitude";
    for (std::size_t t = 0; t < n; ++t) {
      ASSERT_NEAR(e.samples[t + n], e.samples[t], kExact) << excitationKindName(k) << " sample " << t;
      ASSERT_NEAR(e.samples[t + 2 * n], e.samples[t], kExact) << excitationKindName(k) << " sample " << t;
    }
  }
}

TEST(Excitation, TriangleIsTheClosedFormTriangleStartingAtZeroRising) {
  const ExcitationSpec s = spec(ExcitationKind::kTriangle);
  const Excitation e = generateExcitation(s);
  const std::size_t n = e.period_samples;
  for (std::size_t t = 0; t < e.samples.size(); ++t) {
    // (2 / pi) asin(sin(phase)): an independent form of the same triangle.
    const double expected = s.amplitude * (2.0 / M_PI) * std::asin(std::sin(2.0 * M_PI * double(t % n) / double(n)));
    ASSERT_NEAR(e.samples[t], expected, 1e-7) << "sample " << t;  // asin loses digits near the peaks
  }
  EXPECT_NEAR(e.crest_factor, std::sqrt(3.0), 1e-6);  // peak / rms of a triangle
}

TEST(Excitation, MultisineExcitesOnlyLogSpacedExactBinsOfTheBand) {
  ExcitationSpec s = spec(ExcitationKind::kMultisine);
  s.f_min = 10.0;
  s.f_max = 1000.0;
  const Excitation e = generateExcitation(s);
  const std::size_t n = e.period_samples;
  ASSERT_FALSE(e.excited_bins.empty());
  EXPECT_NEAR(e.excited_frequencies.front(), 10.0, 1e-9);   // bin 2 of a 0.2 s period (5 Hz bins)
  EXPECT_NEAR(e.excited_frequencies.back(), 1000.0, 1e-9);  // bin 200
  // 40 lines per decade where bins allow: log10(1000/10) * 40 = 80 at most, every bin below 5/(10^(1/40)-1).
  EXPECT_GE(e.excited_bins.size(), 50u);
  EXPECT_LE(e.excited_bins.size(), 81u);
  const double line = lineAmplitude(e.samples, n, e.excited_bins[0]);
  for (std::size_t i = 0; i < e.excited_bins.size(); ++i) {
    EXPECT_NEAR(e.excited_frequencies[i], e.excited_bins[i] * 5.0, 1e-9);
    EXPECT_NEAR(lineAmplitude(e.samples, n, e.excited_bins[i]), line, 1e-9 * line) << "flat spectrum, bin " << i;
    if (i > 0) EXPECT_GT(e.excited_bins[i], e.excited_bins[i - 1]);
  }
  // Nothing outside the excited bins (no leakage: every line sits on a bin of the period).
  std::size_t quiet = 0;
  for (std::size_t k = 1; k < n / 2; ++k) {
    if (std::find(e.excited_bins.begin(), e.excited_bins.end(), k) != e.excited_bins.end()) continue;
    ASSERT_LT(lineAmplitude(e.samples, n, k), 1e-9 * line) << "bin " << k;
    ++quiet;
  }
  EXPECT_EQ(quiet, n / 2 - 1 - e.excited_bins.size());
  // Crest factor stated = peak / rms of the samples.
  double ss = 0.0;
  for (std::size_t t = 0; t < n; ++t) ss += e.samples[t] * e.samples[t];
  EXPECT_NEAR(e.crest_factor, s.amplitude / std::sqrt(ss / n), 1e-9);
}

TEST(Excitation, CrestFactorReductionReachesBelowSchroederPhasesAlone) {
  // Given the 1 Hz - 2 kHz band on a 1 s period (~100 log-spaced lines), Schroeder phases give a crest factor
  // near 2 for log spacing; clip-and-project towards 1.6 must bring it measurably lower, lines staying flat.
  ExcitationSpec s = spec(ExcitationKind::kMultisine);
  s.period = 1.0;
  s.periods = 1;
  s.transient_periods = 0;
  const Excitation schroeder = generateExcitation(s);
  s.crest_factor = 1.6;
  const Excitation reduced = generateExcitation(s);
  EXPECT_GT(schroeder.crest_factor, 1.7);
  EXPECT_LT(reduced.crest_factor, schroeder.crest_factor - 0.1);
  EXPECT_GE(reduced.crest_factor, 1.3);  // no multisine of ~100 lines gets near a square wave's 1
  const std::size_t n = reduced.period_samples;
  const double line = lineAmplitude(reduced.samples, n, reduced.excited_bins[0]);
  for (std::size_t k : reduced.excited_bins) EXPECT_NEAR(lineAmplitude(reduced.samples, n, k), line, 1e-9 * line);
  // What the lower crest factor buys at the same peak: larger lines (rms = amplitude / cf).
  EXPECT_GT(line, lineAmplitude(schroeder.samples, n, schroeder.excited_bins[0]) * 1.05);
}

TEST(Excitation, SquareWaveIsThePapersSignalWithItsOddHarmonicsInTheBand) {
  ExcitationSpec s = spec(ExcitationKind::kSquare);
  s.f_min = 5.0;
  s.f_max = 100.0;
  const Excitation e = generateExcitation(s);
  EXPECT_NEAR(e.samples[0], 0.5, kExact);
  EXPECT_NEAR(e.samples[1999], 0.5, kExact);
  EXPECT_NEAR(e.samples[2000], -0.5, kExact);
  EXPECT_NEAR(e.crest_factor, 1.0, kExact);
  ASSERT_EQ(e.excited_bins.size(), 10u);  // 5, 15, ..., 95 Hz
  EXPECT_NEAR(e.excited_frequencies[1], 15.0, 1e-9);
  // Fourier: line k of a +-A square has amplitude 4 A / (pi k).
  EXPECT_NEAR(lineAmplitude(e.samples, e.period_samples, 3), 4 * 0.5 / (M_PI * 3), 1e-3);
}

TEST(Excitation, SweptSineAndPrbsAreBroadbandWithTheirEnergyInTheBand) {
  const Excitation sweep = generateExcitation(spec(ExcitationKind::kSweptSine));
  EXPECT_TRUE(sweep.excited_frequencies.empty());
  const Excitation prbs = generateExcitation(spec(ExcitationKind::kPrbs));
  EXPECT_TRUE(prbs.excited_frequencies.empty());
  EXPECT_NEAR(prbs.crest_factor, 1.0, 1e-3);  // balanced +-A chips: rms = peak
  // PRBS chips: 2.5 x 2 kHz = 5 kHz clock, 4 samples per chip.
  for (std::size_t t = 0; t < 4000; t += 4)
    for (std::size_t i = 1; i < 4; ++i) ASSERT_NEAR(prbs.samples[t + i], prbs.samples[t], kExact) << t;
  // The sweep passes 100 Hz in its middle part: a line there carries energy, one far above the band nearly none.
  const double in_band = lineAmplitude(sweep.samples, 4000, 20);   // 100 Hz
  const double above = lineAmplitude(sweep.samples, 4000, 1600);   // 8 kHz
  EXPECT_GT(in_band, 30 * above);
}

TEST(Excitation, SameSeedSameSignalOtherSeedOtherPrbs) {
  ExcitationSpec s = spec(ExcitationKind::kPrbs);
  const Excitation a = generateExcitation(s), b = generateExcitation(s);
  s.seed = 2;
  const Excitation c = generateExcitation(s);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  std::size_t differ = 0;
  for (std::size_t t = 0; t < a.samples.size(); ++t) {
    ASSERT_EQ(a.samples[t], b.samples[t]) << "bit-identical per seed, sample " << t;
    differ += a.samples[t] != c.samples[t];
  }
  EXPECT_GT(differ, a.samples.size() / 4);  // independent balanced sequences differ on about half the chips
}

TEST(ExcitationSpec, BadFieldsAreRefusedNamingTheField) {
  ExcitationSpec s = spec(ExcitationKind::kMultisine);
  s.f_max = 10000.0;
  EXPECT_NE(refusal(s).find("f_max"), std::string::npos);
  EXPECT_NE(refusal(s).find("Nyquist"), std::string::npos) << refusal(s);
  s = spec(ExcitationKind::kMultisine);
  s.amplitude = 0.0;
  EXPECT_EQ(refusal(s).rfind("amplitude:", 0), 0u) << refusal(s);
  s = spec(ExcitationKind::kMultisine);
  s.period = 0.10001;
  EXPECT_EQ(refusal(s).rfind("period, sample_period:", 0), 0u) << refusal(s);
  s = spec(ExcitationKind::kMultisine);
  s.transient_periods = 3;
  EXPECT_EQ(refusal(s).rfind("transient_periods, periods:", 0), 0u) << refusal(s);
  s = spec(ExcitationKind::kMultisine);
  s.crest_factor = 0.5;
  EXPECT_EQ(refusal(s).rfind("crest_factor:", 0), 0u) << refusal(s);
  s = spec(ExcitationKind::kMultisine);
  s.f_min = 1.0;
  s.f_max = 3.0;
  s.period = 0.2;  // 5 Hz bins: none in 1..3 Hz
  EXPECT_NE(refusal(s).find("DFT bin"), std::string::npos) << refusal(s);
  EXPECT_EQ(refusal(spec(ExcitationKind::kSweptSine)), "");
}

TEST(ExcitationKindName, RoundTripsEveryKindAndRefusesUnknownNames) {
  for (ExcitationKind k :
       {ExcitationKind::kSquare, ExcitationKind::kSweptSine, ExcitationKind::kMultisine, ExcitationKind::kPrbs,
        ExcitationKind::kTriangle}) {
    ExcitationKind back = ExcitationKind::kSquare;
    ASSERT_TRUE(excitationKindFromName(excitationKindName(k), &back));
    EXPECT_EQ(back, k);
  }
  ExcitationKind k;
  EXPECT_FALSE(excitationKindFromName("chirp", &k));
}
