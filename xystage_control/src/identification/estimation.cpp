#include "xystage_control/identification/estimation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace xystage_control::identification {

namespace {

constexpr int kSignals = 5;  // r, u_x, u_y, y_x, y_y
constexpr int kRef = 0;
int uIndex(int axis) { return 1 + axis; }
int yIndex(int axis) { return 3 + axis; }

/// DFT of x[begin .. begin + n) times window w (empty: rectangular) at the bins, from a table of e^{-j 2 pi m / n}.
void dftAt(const std::vector<double>& x, std::size_t begin, const std::vector<double>& w,
           const std::vector<std::size_t>& bins, const std::vector<Complex>& twiddle, std::vector<Complex>& out) {
  const std::size_t n = twiddle.size();
  out.assign(bins.size(), Complex(0.0, 0.0));
  for (std::size_t i = 0; i < bins.size(); ++i) {
    double re = 0.0, im = 0.0;
    std::size_t m = 0;
    const std::size_t k = bins[i] % n;
    for (std::size_t t = 0; t < n; ++t) {
      const double v = w.empty() ? x[begin + t] : x[begin + t] * w[t];
      re += v * twiddle[m].real();
      im += v * twiddle[m].imag();
      m += k;
      if (m >= n) m -= n;
    }
    out[i] = Complex(re, im);
  }
}

std::vector<Complex> twiddles(std::size_t n) {
  std::vector<Complex> t(n);
  for (std::size_t m = 0; m < n; ++m) t[m] = std::polar(1.0, -2 * M_PI * static_cast<double>(m) / static_cast<double>(n));
  return t;
}

/// The five signals of a run: r (open loop: the excited u), u_x, u_y, y_x, y_y.
std::array<const std::vector<double>*, kSignals> signalsOf(const RunRecord& run) {
  const int a = run.excited_axis;
  const std::vector<double>* r = run.closed_loop ? &run.r[a] : &run.u[a];
  return {r, &run.u[0], &run.u[1], &run.y[0], &run.y[1]};
}

void checkRun(const RunRecord& run) {
  const std::string who = "run '" + run.name + "': ";
  if (run.excited_axis != 0 && run.excited_axis != 1) throw std::invalid_argument(who + "excited_axis must be x or y");
  const std::size_t n = run.u[0].size();
  for (const std::vector<double>* s : {&run.u[1], &run.y[0], &run.y[1]})
    if (s->size() != n) throw std::invalid_argument(who + "u_x, u_y, y_x, y_y have different lengths");
  if (run.closed_loop && run.r[run.excited_axis].size() != n)
    throw std::invalid_argument(who + "a closed-loop run needs the reference column r of the excited axis, as long "
                                      "as the others");
  for (const auto& s : signalsOf(run))
    for (double v : *s)
      if (!std::isfinite(v)) throw std::invalid_argument(who + "a sample is not finite");
  const std::size_t needed = run.excitation.periodSamples() * static_cast<std::size_t>(run.excitation.periods);
  if (n < needed)
    throw std::invalid_argument(who + std::to_string(n) + " samples, fewer than the excitation's " +
                                std::to_string(run.excitation.periods) + " periods of " +
                                std::to_string(run.excitation.periodSamples()));
}

/// G_b = T_yb / T_u and its standard deviation from the per-average spectra: linearised, with the sample
/// (co)variances of the averaged Y_b and U_a (both referred to R).
double relativeStd(const std::vector<Complex>& u, const std::vector<Complex>& y) {
  const std::size_t m = u.size();
  if (m < 2) return 0.0;
  Complex um(0, 0), ym(0, 0);
  for (std::size_t p = 0; p < m; ++p) {
    um += u[p];
    ym += y[p];
  }
  um /= double(m);
  ym /= double(m);
  if (std::abs(um) == 0.0 || std::abs(ym) == 0.0) return 0.0;
  const Complex g = ym / um;
  double var = 0.0;  // of (Y_p - G U_p): what G's error is made of
  for (std::size_t p = 0; p < m; ++p) var += std::norm((y[p] - ym) - g * (u[p] - um));
  var /= double(m - 1);
  return std::sqrt(var / double(m)) / std::abs(ym);
}

RunResponse periodic(const RunRecord& run) {
  const ExcitationSpec& s = run.excitation;
  const Excitation e = generateExcitation(s);  // for its bins (cheap next to the estimation)
  const std::size_t n = e.period_samples;
  const std::vector<Complex> tw = twiddles(n);
  const auto sig = signalsOf(run);
  const int m = s.periods - s.transient_periods;
  const std::size_t k = e.excited_bins.size();
  // spectra[signal][period][bin]
  std::array<std::vector<std::vector<Complex>>, kSignals> spectra;
  for (int i = 0; i < kSignals; ++i) {
    spectra[i].resize(m);
    for (int p = 0; p < m; ++p)
      dftAt(*sig[i], static_cast<std::size_t>(s.transient_periods + p) * n, {}, e.excited_bins, tw, spectra[i][p]);
  }
  RunResponse out;
  out.frequency = e.excited_frequencies;
  out.averages = m;
  out.method = "periodic: " + std::to_string(m) + " period" + (m == 1 ? "" : "s") + " averaged at " +
               std::to_string(k) + " excited bins";
  for (int a = 0; a < 2; ++a) {
    out.to_u[a].resize(k);
    out.to_y[a].resize(k);
    out.coherence[a].resize(k);
    out.relative_std[a].resize(k);
  }
  const int ua = uIndex(run.excited_axis);
  for (std::size_t b = 0; b < k; ++b) {
    std::array<Complex, kSignals> mean{};
    for (int i = 0; i < kSignals; ++i) {
      for (int p = 0; p < m; ++p) mean[i] += spectra[i][p][b];
      mean[i] /= double(m);
    }
    for (int a = 0; a < 2; ++a) {
      out.to_u[a][b] = mean[uIndex(a)] / mean[kRef];
      out.to_y[a][b] = mean[yIndex(a)] / mean[kRef];
      // gamma^2 = |sum R* Y|^2 / (sum |R|^2 sum |Y|^2) over the periods.
      Complex ry(0, 0);
      double rr = 0.0, yy = 0.0;
      std::vector<Complex> up(m), yp(m);
      for (int p = 0; p < m; ++p) {
        const Complex r = spectra[kRef][p][b], y = spectra[yIndex(a)][p][b];
        ry += std::conj(r) * y;
        rr += std::norm(r);
        yy += std::norm(y);
        // referred to R (the same every period in a steady state, but measured)
        up[p] = spectra[ua][p][b] / r;
        yp[p] = y / r;
      }
      out.coherence[a][b] = rr > 0.0 && yy > 0.0 ? std::norm(ry) / (rr * yy) : 0.0;
      out.relative_std[a][b] = relativeStd(up, yp);
    }
  }
  return out;
}

RunResponse welch(const RunRecord& run, const EstimationOptions& o) {
  const ExcitationSpec& s = run.excitation;
  const std::size_t n = o.welch_segment > 0 ? o.welch_segment : s.periodSamples();
  const std::size_t begin = static_cast<std::size_t>(s.transient_periods) * s.periodSamples();
  const std::size_t end = static_cast<std::size_t>(s.periods) * s.periodSamples();
  if (n < 8 || end - begin < n)
    throw std::invalid_argument("run '" + run.name + "': Welch segment of " + std::to_string(n) +
                                " samples does not fit the " + std::to_string(end - begin) + " samples after the transient");
  const auto step = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(double(n) * (1.0 - o.welch_overlap))));
  const double df = 1.0 / (double(n) * s.sample_period);
  const std::vector<std::size_t> bins = logSpacedBins(s.f_min, s.f_max, df, s.lines_per_decade);
  if (bins.empty())
    throw std::invalid_argument("run '" + run.name + "': no bin of the " + std::to_string(n) +
                                "-sample Welch segment lies in [f_min, f_max]");
  std::vector<double> w(n);
  for (std::size_t t = 0; t < n; ++t) w[t] = 0.5 * (1.0 - std::cos(2 * M_PI * double(t) / double(n)));  // periodic Hann
  const std::vector<Complex> tw = twiddles(n);
  const auto sig = signalsOf(run);
  const std::size_t k = bins.size();
  std::array<std::vector<Complex>, kSignals> cross;  // S_r,signal
  std::array<std::vector<double>, kSignals> autos;   // S_signal,signal
  for (int i = 0; i < kSignals; ++i) {
    cross[i].assign(k, Complex(0, 0));
    autos[i].assign(k, 0.0);
  }
  std::array<std::vector<Complex>, kSignals> x;
  int segments = 0;
  for (std::size_t at = begin; at + n <= end; at += step, ++segments) {
    for (int i = 0; i < kSignals; ++i) dftAt(*sig[i], at, w, bins, tw, x[i]);
    for (int i = 0; i < kSignals; ++i)
      for (std::size_t b = 0; b < k; ++b) {
        cross[i][b] += std::conj(x[kRef][b]) * x[i][b];
        autos[i][b] += std::norm(x[i][b]);
      }
  }
  RunResponse out;
  out.averages = segments;
  out.method = "H1 Welch: " + std::to_string(segments) + " Hann segments of " + std::to_string(n) + " samples, " +
               std::to_string(int(std::lround(o.welch_overlap * 100))) + " % overlap";
  for (std::size_t b = 0; b < k; ++b) out.frequency.push_back(double(bins[b]) * df);
  for (int a = 0; a < 2; ++a) {
    out.to_u[a].resize(k);
    out.to_y[a].resize(k);
    out.coherence[a].resize(k);
    out.relative_std[a].resize(k);
    for (std::size_t b = 0; b < k; ++b) {
      const double srr = autos[kRef][b];
      out.to_u[a][b] = cross[uIndex(a)][b] / srr;
      out.to_y[a][b] = cross[yIndex(a)][b] / srr;
      const double syy = autos[yIndex(a)][b];
      const double g2 = srr > 0.0 && syy > 0.0 ? std::norm(cross[yIndex(a)][b]) / (srr * syy) : 0.0;
      out.coherence[a][b] = g2;
      // Bendat & Piersol: the random error of |H1| is sqrt(1 - gamma^2) / (|gamma| sqrt(2 n_d)).
      out.relative_std[a][b] = g2 > 0.0 ? std::sqrt((1.0 - g2) / (2.0 * segments * g2)) : 1.0;
    }
  }
  return out;
}

}  // namespace

std::vector<Complex> RunResponse::column(int output) const {
  std::vector<Complex> g(frequency.size());
  for (std::size_t b = 0; b < g.size(); ++b) g[b] = to_y[output][b] / to_u[excited_axis][b];
  return g;
}

RunResponse estimateRun(const RunRecord& run, const EstimationOptions& options) {
  run.excitation.validate();
  checkRun(run);
  const ExcitationKind kind = run.excitation.kind;
  RunResponse out = kind == ExcitationKind::kMultisine || kind == ExcitationKind::kSquare ? periodic(run)
                                                                                        : welch(run, options);
  out.excited_axis = run.excited_axis;
  out.closed_loop = run.closed_loop;
  out.amplitude = run.amplitude;
  if (run.closed_loop) out.method += "; closed loop: indirect, G = S_ry / S_ru";
  return out;
}

PlantResponse combineRuns(const RunResponse& run_x, const RunResponse& run_y) {
  if (run_x.excited_axis != 0) throw std::invalid_argument("--run-x: the run excites y, not x");
  if (run_y.excited_axis != 1) throw std::invalid_argument("--run-y: the run excites x, not y");
  bool same = run_x.frequency.size() == run_y.frequency.size();
  for (std::size_t b = 0; same && b < run_x.frequency.size(); ++b)
    same = std::abs(run_x.frequency[b] - run_y.frequency[b]) <= 1e-9 * run_x.frequency[b];
  if (!same)
    throw std::invalid_argument("the x and y runs have different frequency grids: use the same excitation kind, band "
                                "(f_min, f_max) and period for both");
  PlantResponse p;
  p.frequency = run_x.frequency;
  p.method = "x: " + run_x.method + " | y: " + run_y.method + " | G = [T_y] [T_u]^-1 over both runs";
  const std::array<const RunResponse*, 2> runs{&run_x, &run_y};
  for (int out = 0; out < 2; ++out)
    for (int in = 0; in < 2; ++in) {
      p.g[out][in].resize(p.frequency.size());
      p.coherence[out][in] = runs[in]->coherence[out];
      p.relative_std[out][in] = runs[in]->relative_std[out];
    }
  for (std::size_t b = 0; b < p.frequency.size(); ++b) {
    // Y = G U with the columns of Y and U the two runs: G = Y U^-1.
    const Complex u00 = run_x.to_u[0][b], u10 = run_x.to_u[1][b], u01 = run_y.to_u[0][b], u11 = run_y.to_u[1][b];
    const Complex det = u00 * u11 - u01 * u10;
    for (int out = 0; out < 2; ++out) {
      const Complex y0 = run_x.to_y[out][b], y1 = run_y.to_y[out][b];
      p.g[out][0][b] = (y0 * u11 - y1 * u10) / det;
      p.g[out][1][b] = (y1 * u00 - y0 * u01) / det;
    }
  }
  return p;
}

}  // namespace xystage_control::identification
