// The transfer-function fit (fit.h): one fit of given orders (fitOnce: SK, pole reflection and the sampled-domain
// refinement of fit_steps.h), the report of its errors, and the slow-pole rule over the orders.
#include "xystage_control/identification/fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Dense>

#include "fit_steps.h"
#include "xystage_control/control/loop_design.h"  // discreteFrequencyResponse

namespace xystage_control::identification {

using Complex = std::complex<double>;
using fit_steps::damped;
using fit_steps::Refinement;
using fit_steps::refineSampled;
using fit_steps::reflectUnstablePoles;
using fit_steps::sanathananKoerner;
using fit_steps::ScaledModel;

namespace {

constexpr double kMaxCoherenceWeight = 1e4;

double wrapDeg(double deg) {
  while (deg > 180.0) deg -= 360.0;
  while (deg <= -180.0) deg += 360.0;
  return deg;
}

std::string formatRoot(Complex r) {
  char text[80];
  std::snprintf(text, sizeof(text), "%.4g%+.4gj rad/s", r.real(), r.imag());
  return text;
}

}  // namespace

std::vector<Complex> polynomialRoots(const std::vector<double>& coefficients) {
  std::size_t first = 0;
  while (first < coefficients.size() && coefficients[first] == 0.0) ++first;
  const int n = static_cast<int>(coefficients.size() - first) - 1;
  if (n < 1) return {};
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) c(0, j) = -coefficients[first + 1 + j] / coefficients[first];
  for (int i = 1; i < n; ++i) c(i, i - 1) = 1.0;
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(c, false).eigenvalues();
  std::vector<Complex> roots(ev.data(), ev.data() + n);
  std::sort(roots.begin(), roots.end(), [](Complex x, Complex y) { return std::abs(x) < std::abs(y); });
  return roots;
}

double couplingLevelDb(const std::vector<Complex>& cross, const std::vector<Complex>& direct,
                       const std::vector<double>& coherence, double min_coherence) {
  std::vector<double> db;
  for (std::size_t i = 0; i < cross.size() && i < direct.size() && i < coherence.size(); ++i)
    if (coherence[i] >= min_coherence && std::abs(direct[i]) > 0.0 && std::abs(cross[i]) > 0.0)
      db.push_back(20.0 * std::log10(std::abs(cross[i] / direct[i])));
  if (db.empty()) return std::nan("");
  std::sort(db.begin(), db.end());
  const std::size_t k = db.size();
  return k % 2 == 1 ? db[k / 2] : 0.5 * (db[k / 2 - 1] + db[k / 2]);
}

namespace {

/// The corrected data and the model's magnitude (%) and phase (deg) error at every point, and their largest values
/// over the fitted points inside the report band.
void reportErrors(const std::vector<double>& frequency, const std::vector<Complex>& response,
                  const std::vector<Complex>& correction, const FitOptions& o, FitResult* out) {
  FitResult& r = *out;
  r.data.resize(frequency.size());
  r.magnitude_error.resize(frequency.size());
  r.phase_error.resize(frequency.size());
  for (std::size_t i = 0; i < frequency.size(); ++i) {
    r.data[i] = response[i] * correction[i];
    const Complex g = r.model.frequencyResponse(frequency[i]);
    r.magnitude_error[i] = 100.0 * (std::abs(g) / std::abs(r.data[i]) - 1.0);
    r.phase_error[i] = wrapDeg(std::arg(g / r.data[i]) * 180.0 / M_PI);
    if (r.used[i] && frequency[i] >= o.report_min && frequency[i] <= o.report_max) {
      r.max_magnitude_error = std::max(r.max_magnitude_error, std::abs(r.magnitude_error[i]));
      r.max_phase_error = std::max(r.max_phase_error, std::abs(r.phase_error[i]));
    }
  }
}

/// The model's ZOH discretisation against the raw (sampled-loop) estimate: see FitResult::measured_weighted_error.
void measuredErrors(const std::vector<double>& frequency, const std::vector<Complex>& response,
                    const std::vector<double>& coherence, const FitOptions& o, FitResult* out) {
  FitResult& r = *out;
  const xystage_driver::DiscreteStateSpace d = xystage_driver::DiscreteStateSpace::zeroOrderHold(r.model, o.sample_period);
  double sum = 0.0, weight = 0.0;
  for (std::size_t i = 0; i < frequency.size(); ++i) {
    if (!r.used[i] || frequency[i] < o.report_min || frequency[i] > o.report_max) continue;
    const Complex ratio = discreteFrequencyResponse(d, frequency[i], o.sample_period) / response[i];
    sum += coherence[i] * std::norm(ratio - 1.0);
    weight += coherence[i];
    r.measured_max_magnitude_error = std::max(r.measured_max_magnitude_error, 100.0 * std::abs(std::abs(ratio) - 1.0));
    r.measured_max_phase_error = std::max(r.measured_max_phase_error, std::abs(std::arg(ratio)) * 180.0 / M_PI);
  }
  r.measured_weighted_error = weight > 0.0 ? 100.0 * std::sqrt(sum / weight) : 0.0;
}

/// One fit; dc_gain > 0 (m/V) holds its DC gain there.
FitResult fitOnce(const std::vector<double>& frequency, const std::vector<Complex>& response,
                  const std::vector<double>& coherence, const FitOptions& o, double dc_gain) {
  if (response.size() != frequency.size() || coherence.size() != frequency.size())
    throw std::invalid_argument("fit: frequency, response and coherence have different lengths");
  if (o.numerator_order < 0 || o.denominator_order < 1)
    throw std::invalid_argument("fit: orders must be numerator >= 0, denominator >= 1");
  if (o.numerator_order > o.denominator_order)
    throw FitError("fit of order " + std::to_string(o.numerator_order) + "/" + std::to_string(o.denominator_order) +
                   " would be improper (numerator order above the denominator's): the plant file needs a proper plant");
  const int m = o.numerator_order, n = o.denominator_order;
  FitResult r;
  r.frequency = frequency;
  r.used.assign(frequency.size(), false);
  std::vector<std::size_t> idx;
  double f_top = 0.0;
  for (std::size_t i = 0; i < frequency.size(); ++i) {
    if (coherence[i] >= o.min_coherence && std::abs(response[i]) > 0.0 && std::isfinite(std::abs(response[i])) &&
        frequency[i] > 0.0) {
      r.used[i] = true;
      idx.push_back(i);
      f_top = std::max(f_top, frequency[i]);
    }
  }
  const std::size_t unknowns = static_cast<std::size_t>(m + 1 + n);
  if (2 * idx.size() < unknowns + 2)
    throw FitError("fit: only " + std::to_string(idx.size()) + " points with coherence >= " +
                   std::to_string(o.min_coherence) + ", too few for " + std::to_string(unknowns) + " coefficients");
  const double w0 = 2 * M_PI * f_top;
  // Magnitude scale of the data (m/V ~ 1e-6): keep the numbers near 1.
  std::vector<double> mags;
  for (std::size_t i : idx) mags.push_back(std::abs(response[i]));
  std::nth_element(mags.begin(), mags.begin() + mags.size() / 2, mags.end());
  const double h0 = mags[mags.size() / 2];

  std::vector<Complex> correction(frequency.size());
  for (std::size_t i = 0; i < frequency.size(); ++i)
    correction[i] = o.zoh_correction ? std::polar(1.0, M_PI * frequency[i] * o.sample_period) : Complex(1, 0);
  const int passes = o.zoh_correction ? 1 + std::max(0, o.zoh_iterations) : 1;
  std::vector<double> num, den;
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<Complex> s, h;
    std::vector<double> w;
    for (std::size_t i : idx) {
      const Complex hc = response[i] * correction[i] / h0;
      s.emplace_back(0.0, 2 * M_PI * frequency[i] / w0);
      h.push_back(hc);
      const double g2 = std::min(coherence[i], 1.0);
      const double cw = g2 >= 1.0 ? kMaxCoherenceWeight : std::min(kMaxCoherenceWeight, g2 / (1.0 - g2));
      w.push_back(std::sqrt(cw) / std::abs(hc));
    }
    ScaledModel sm = sanathananKoerner(s, h, w, m, n, o.iterations, o.tolerance, dc_gain / h0, &r.sk_iterations);
    r.reflected_poles += reflectUnstablePoles(&sm, s, h, w, m, n, dc_gain / h0);
    // Back to s: num_j = h0 b_j w0^(n-j), den_l = a_l w0^(n-l), highest power first.
    num.assign(m + 1, 0.0);
    den.assign(n + 1, 0.0);
    den[0] = 1.0;
    for (int j = 0; j <= m; ++j) num[m - j] = h0 * sm.b[j] * std::pow(w0, n - j);
    for (int l = 0; l < n; ++l) den[n - l] = sm.a[l] * std::pow(w0, n - l);
    for (double c : num)
      if (!std::isfinite(c)) throw FitError("fit: a numerator coefficient is not finite (ill-conditioned data)");
    for (double c : den)
      if (!std::isfinite(c)) throw FitError("fit: a denominator coefficient is not finite (ill-conditioned data)");
    r.poles = polynomialRoots(den);
    for (Complex p : r.poles)
      if (!damped(p))
        throw FitError("fit of order " + std::to_string(m) + "/" + std::to_string(n) + " is unstable: pole at " +
                       formatRoot(p) + (p.real() < 0.0 ? " (damping ratio below 1e-4)" : "") +
                       "; try other orders (--order), a narrower band or more periods");
    r.model = xystage_driver::TransferFunction(num, den);
    if (!o.zoh_correction) break;
    if (pass + 1 == passes) {
      if (o.refine_iterations > 0) {
        std::vector<double> fi, wi;
        std::vector<Complex> hi;
        for (std::size_t k = 0; k < idx.size(); ++k) {
          fi.push_back(frequency[idx[k]]);
          hi.push_back(response[idx[k]]);
          wi.push_back(w[k] * std::abs(h[k]));  // the coherence factor; the relative error is in the residual
        }
        const Refinement ref = refineSampled(fi, hi, wi, num, den, o.sample_period, o.refine_iterations, dc_gain);
        num = ref.num;
        den = ref.den;
        r.refine_iterations = ref.iterations;
        r.poles = polynomialRoots(den);
        r.model = xystage_driver::TransferFunction(num, den);
      }
    }
    // The exact correction of this model, for the next pass or for the data reported.
    {
      const xystage_driver::DiscreteStateSpace d =
          xystage_driver::DiscreteStateSpace::zeroOrderHold(r.model, o.sample_period);
      for (std::size_t i = 0; i < frequency.size(); ++i)
        correction[i] =
            r.model.frequencyResponse(frequency[i]) / discreteFrequencyResponse(d, frequency[i], o.sample_period);
    }
    if (pass + 1 == passes) break;
  }
  r.zeros = polynomialRoots(num);
  reportErrors(frequency, response, correction, o, &r);
  double slowest = -1e300;
  for (Complex p : r.poles) slowest = std::max(slowest, p.real());
  char text[200];
  std::snprintf(text, sizeof(text),
                "order %d/%d, %d SK iterations + %d sampled-domain refinement steps, stable "
                "(slowest pole real part %.4g rad/s), proper, %zu of %zu points fitted",
                m, n, r.sk_iterations, r.refine_iterations, slowest, idx.size(), frequency.size());
  r.summary = text;
  if (r.reflected_poles > 0)
    r.summary +=
        "; " + std::to_string(r.reflected_poles) + " unstable or undamped SK pole(s) moved into the left half-plane";
  return r;
}

/// The data's low-frequency asymptote: the DC gain K of a first-order model K / (1 + s tau) fitted (linear least
/// squares on 1 / H, relative error) to the fitted points of the lowest decade; |H| of the lowest point when that
/// model is not a low-pass (c0 <= 0) or fewer than 2 points lie there.
double lowFrequencyAsymptote(const FitResult& r) {
  double f_low = 0.0;
  for (std::size_t i = 0; i < r.frequency.size(); ++i)
    if (r.used[i] && (f_low == 0.0 || r.frequency[i] < f_low)) f_low = r.frequency[i];
  std::vector<std::size_t> pts;
  for (std::size_t i = 0; i < r.frequency.size(); ++i)
    if (r.used[i] && r.frequency[i] <= 10.0 * f_low) pts.push_back(i);
  double lowest = 0.0;
  for (std::size_t i : pts)
    if (r.frequency[i] == f_low) lowest = std::abs(r.data[i]);
  if (pts.size() < 2) return lowest;
  // minimise sum |H_i (c0 + c1 j w_i) - 1|^2 over real c0, c1
  Eigen::MatrixXd a(2 * pts.size(), 2);
  Eigen::VectorXd b(2 * pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const Complex h = r.data[pts[k]];
    const Complex hs = h * Complex(0.0, 2 * M_PI * r.frequency[pts[k]]);
    a(2 * k, 0) = h.real();
    a(2 * k + 1, 0) = h.imag();
    a(2 * k, 1) = hs.real();
    a(2 * k + 1, 1) = hs.imag();
    b(2 * k) = 1.0;
    b(2 * k + 1) = 0.0;
  }
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  return c[0] > 0.0 && std::isfinite(c[0]) ? 1.0 / c[0] : lowest;
}

double slowestPoleMagnitude(const FitResult& r) {
  double slowest = std::numeric_limits<double>::infinity();
  for (Complex p : r.poles) slowest = std::min(slowest, std::abs(p));
  return slowest;
}

}  // namespace

namespace {
FitResult fitWithSlowPoleRule(const std::vector<double>& frequency, const std::vector<Complex>& response,
                              const std::vector<double>& coherence, const FitOptions& o);
}  // namespace

FitResult fitTransferFunction(const std::vector<double>& frequency, const std::vector<Complex>& response,
                              const std::vector<double>& coherence, const FitOptions& o) {
  FitResult r = fitWithSlowPoleRule(frequency, response, coherence, o);
  measuredErrors(frequency, response, coherence, o, &r);
  const double magnitude = std::max(r.max_magnitude_error, r.measured_max_magnitude_error);
  const double phase = std::max(r.max_phase_error, r.measured_max_phase_error);
  if (magnitude > o.warn_magnitude_error || phase > o.warn_phase_error) {
    char text[320];
    std::snprintf(text, sizeof(text),
                  "; WARNING: the fit misses the data by up to %.3g %% / %.3g deg between %g and "
                  "%g Hz: the stage is not linear at this amplitude (hysteresis: see the gain per amplitude) or the "
                  "orders are too low (--order)",
                  magnitude, phase, o.report_min, o.report_max);
    r.summary += text;
    r.quality_warning = true;
  }
  return r;
}

namespace {
FitResult fitWithSlowPoleRule(const std::vector<double>& frequency, const std::vector<Complex>& response,
                              const std::vector<double>& coherence, const FitOptions& o) {
  FitResult r = fitOnce(frequency, response, coherence, o, 0.0);
  if (!(o.min_pole_fraction > 0.0)) return r;
  double f_low = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < frequency.size(); ++i)
    if (r.used[i]) f_low = std::min(f_low, frequency[i]);
  const double floor = o.min_pole_fraction * 2 * M_PI * f_low;
  if (slowestPoleMagnitude(r) >= floor) return r;
  // A pole below the band (hysteresis and creep bend the lowest lines: the free fit puts a pole near the origin
  // and an absurd DC gain) is not determined by the data: refit with the DC gain held at the data's asymptote.
  char why[320];
  std::snprintf(why, sizeof(why),
                "the free fit's slowest pole (%.3g rad/s, DC gain %.4g um/V) lies below %.3g x the "
                "lowest fitted frequency (%.3g rad/s), which the data do not determine",
                slowestPoleMagnitude(r), r.model.dcGain() * 1e6, o.min_pole_fraction, 2 * M_PI * f_low);
  const double anchor = lowFrequencyAsymptote(r);
  if (!(anchor > 0.0)) throw FitError(std::string("fit: ") + why + ", and no low-frequency gain to hold it at");
  FitResult held;
  try {
    held = fitOnce(frequency, response, coherence, o, anchor);
  } catch (const FitError& e) {
    throw FitError(std::string("fit: ") + why + "; refitted with the DC gain held at the data's low-frequency " +
                   "asymptote: " + e.what());
  }
  if (slowestPoleMagnitude(held) < floor) {
    // Kept, not refused (its DC gain is the data's, not 1e7 um/V), but said loudly: the slow pole sits with a zero
    // next to it (a near-cancelling pair below the band, how a rational model follows the hysteresis lag).
    char text[320];
    std::snprintf(text, sizeof(text),
                  "; DC gain held at the data's low-frequency asymptote %.4f um/V; WARNING: the "
                  "slowest pole is still %.3g rad/s, below the data: excite lower (f_min), identify at a larger "
                  "amplitude or try other orders (--order)",
                  anchor * 1e6, slowestPoleMagnitude(held));
    held.dc_anchor = anchor;
    held.slow_pole_warning = true;
    held.dc_note = std::string(why) + text;
    held.summary += text;
    return held;
  }
  held.dc_anchor = anchor;
  char text[120];
  std::snprintf(text, sizeof(text), "; DC gain held at the data's low-frequency asymptote %.4f um/V", anchor * 1e6);
  held.dc_note = std::string(why) + text;
  held.summary += text;
  return held;
}
}  // namespace

}  // namespace xystage_control::identification
