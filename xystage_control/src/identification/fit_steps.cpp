// The three steps of one transfer-function fit (fit_steps.h): Sanathanan-Koerner iterations from Levy's start,
// the reflection of unstable or undamped poles, and the output-error refinement in the sampled domain.
#include "fit_steps.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "xystage_control/control/loop_design.h"  // discreteFrequencyResponse
#include "xystage_control/identification/fit.h"   // polynomialRoots

namespace xystage_control::identification::fit_steps {

// Ridge on the relative coefficient changes of the sampled-domain refinement: a resonance pair at the Nyquist
// frequency (both plants' 10 kHz pair) and its mirror image about it have the same sampled response, so the
// refinement has flat directions; the ridge keeps it at the candidate nearest to the SK fit along them.
constexpr double kRefinePenalty = 1e-4;  // gamma^2 / (1 - gamma^2) capped: noise-free points weigh alike

// A pole this close to the imaginary axis (damping ratio -Re p / |p| below it) counts as unstable: an undamped
// resonance is no plant model (seen on the simulator's defaults: a pair at Re -3e-11 rad/s, 67 % error), and a
// real piezo stage's lightest mode is damped ~1e-2.
constexpr double kMinDampingRatio = 1e-4;

bool damped(Complex p) {
  return p.real() < -kMinDampingRatio * std::abs(p);
}
constexpr double kReflectedDampingRatio = 0.05;

/// Sanathanan-Koerner iterations from Levy's start on points (s_i, h_i, w_i) in the normalised variable.
ScaledModel sanathananKoerner(const std::vector<Complex>& s, const std::vector<Complex>& h,
                              const std::vector<double>& w, int m, int n, int iterations, double tolerance, double dc,
                              int* used_iterations) {
  // dc > 0: the DC gain b_0 / a_0 held at dc (normalised units) by b_0 = dc a_0, so b_0's column goes and a_0's
  // becomes dc - h: the same least squares with one unknown fewer.
  const bool tied = dc > 0.0;
  const int p = static_cast<int>(s.size());
  const int q = m + 1 + n;
  ScaledModel model;
  model.b = Eigen::VectorXd::Zero(m + 1);
  model.a = Eigen::VectorXd::Zero(n);
  std::vector<double> d_prev(p, 1.0);  // |D_{k-1}(s_i)|, Levy: 1
  Eigen::MatrixXd A(2 * p, q);
  Eigen::VectorXd rhs(2 * p);
  int it = 0;
  for (; it < iterations; ++it) {
    for (int i = 0; i < p; ++i) {
      const double wi = w[i] / d_prev[i];
      Complex sp(1, 0);
      for (int j = 0; j <= m; ++j, sp *= s[i]) {
        A(2 * i, j) = wi * sp.real();
        A(2 * i + 1, j) = wi * sp.imag();
      }
      sp = Complex(1, 0);
      for (int l = 0; l < n; ++l, sp *= s[i]) {
        const Complex c = -h[i] * sp;
        A(2 * i, m + 1 + l) = wi * c.real();
        A(2 * i + 1, m + 1 + l) = wi * c.imag();
      }
      const Complex r = h[i] * std::pow(s[i], n);
      rhs(2 * i) = wi * r.real();
      rhs(2 * i + 1) = wi * r.imag();
      if (tied) {
        A(2 * i, 0) = 0.0;
        A(2 * i + 1, 0) = 0.0;
        A(2 * i, m + 1) = wi * (dc - h[i]).real();
        A(2 * i + 1, m + 1) = wi * (dc - h[i]).imag();
      }
    }
    // Columns to unit norm: the powers of s span many decades even normalised.
    Eigen::VectorXd scale = A.colwise().norm().transpose();
    for (int c = 0; c < q; ++c)
      if (scale[c] > 0.0)
        A.col(c) /= scale[c];
      else
        scale[c] = 1.0;
    Eigen::VectorXd theta = A.colPivHouseholderQr().solve(rhs).cwiseQuotient(scale);
    if (tied) theta[0] = dc * theta[m + 1];
    const Eigen::VectorXd a_new = theta.tail(n);
    const double change = (a_new - model.a).norm() / std::max(1e-300, a_new.norm());
    model.b = theta.head(m + 1);
    model.a = a_new;
    for (int i = 0; i < p; ++i) d_prev[i] = std::abs(model.den(s[i]));
    if (it > 0 && change < tolerance) {
      ++it;
      break;
    }
  }
  *used_iterations = it;
  return model;
}

/// Moves the SK poles that are unstable or undamped (damping ratio below kMinDampingRatio) into the left half-plane,
/// mirrored (p -> -conj p) and damped at least kReflectedDampingRatio, and refits the numerator for that
/// denominator (linear least squares, same weights). Why: with sensor noise and a band that barely sees the 10 kHz
/// pair, SK sometimes spends that pair on a near-cancelling pole-zero pair inside the band, next to the axis on
/// either side (seen: 1.07+3944j and -0.27+3907j rad/s); the numerator refit moves its zeros along. Data of a really
/// unstable plant are not fitted this way: the change is kept only when its weighted squared error is at most
/// kReflectionCostRatio x the unchanged fit's (for the spurious pair both fit alike; an unstable resonance's mirror
/// misses its phase by up to 180 deg). Returns the number of poles moved (0: the model is unchanged, including when
/// the change was not kept).
int reflectUnstablePoles(ScaledModel* model, const std::vector<Complex>& s, const std::vector<Complex>& h,
                         const std::vector<double>& w, int m, int n, double dc) {
  constexpr double kReflectionCostRatio = 4.0;
  auto cost = [&](const ScaledModel& x) {
    double c = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) c += std::norm(w[i] * (x.num(s[i]) / x.den(s[i]) - h[i]));
    return c;
  };
  const ScaledModel original = *model;
  std::vector<double> coefficients(n + 1);  // highest power first, monic
  coefficients[0] = 1.0;
  for (int l = 0; l < n; ++l) coefficients[n - l] = model->a[l];
  std::vector<Complex> roots = polynomialRoots(coefficients);
  int reflected = 0;
  for (Complex& r : roots)
    if (!damped(r)) {
      // Mirrored, and damped at least kReflectedDampingRatio: the spurious pair sits next to the axis (ratio ~1e-4),
      // where its mirror would still be refused as undamped; the numerator refit moves its zeros along.
      r = Complex(-std::max(std::abs(r.real()), kReflectedDampingRatio * std::abs(r)), r.imag());
      ++reflected;
    }
  if (reflected == 0) return 0;
  std::vector<Complex> poly{Complex(1, 0)};  // highest power first
  for (Complex r : roots) {
    std::vector<Complex> next(poly.size() + 1, Complex(0, 0));
    for (std::size_t i = 0; i < poly.size(); ++i) {
      next[i] += poly[i];
      next[i + 1] -= poly[i] * r;
    }
    poly.swap(next);
  }
  for (int l = 0; l < n; ++l) model->a[l] = poly[n - l].real();
  // Numerator for this denominator: minimise sum w_i^2 |N(s_i) - h_i D(s_i)|^2 / |D(s_i)|^2 (b_0 = dc a_0 when held).
  const bool tied = dc > 0.0;
  const int p = static_cast<int>(s.size());
  const int first = tied ? 1 : 0;
  Eigen::MatrixXd A(2 * p, m + 1 - first);
  Eigen::VectorXd rhs(2 * p);
  for (int i = 0; i < p; ++i) {
    const Complex d = model->den(s[i]);
    const double wi = w[i] / std::abs(d);
    Complex sp(1, 0);
    for (int j = 0; j <= m; ++j, sp *= s[i])
      if (j >= first) {
        A(2 * i, j - first) = wi * sp.real();
        A(2 * i + 1, j - first) = wi * sp.imag();
      }
    const Complex target = wi * (h[i] * d - (tied ? Complex(dc * model->a[0], 0) : Complex(0, 0)));
    rhs(2 * i) = target.real();
    rhs(2 * i + 1) = target.imag();
  }
  Eigen::VectorXd scale = A.colwise().norm().transpose();
  for (int c = 0; c < A.cols(); ++c)
    if (scale[c] > 0.0)
      A.col(c) /= scale[c];
    else
      scale[c] = 1.0;
  const Eigen::VectorXd theta = A.colPivHouseholderQr().solve(rhs).cwiseQuotient(scale);
  if (tied) model->b[0] = dc * model->a[0];
  for (int j = first; j <= m; ++j) model->b[j] = theta[j - first];
  if (!(cost(*model) <= kReflectionCostRatio * cost(original))) {
    *model = original;  // the data want the unstable pole: the caller refuses the fit and names it
    return 0;
  }
  return reflected;
}

/// Output-error refinement in the sampled domain: Levenberg-Marquardt on the relative coefficient changes p
/// (c_i = c0_i (1 + p_i), the monic 1 kept) of sum_i w_i^2 |G_d(e^{j w_i Ts}) / H_i - 1|^2, with G_d the exact
/// ZOH discretisation of the continuous candidate; steps that leave it unstable are refused. This is what pins the
/// aliasing of the part of G above the band, which the correction iterations alone determine only slowly.
namespace {

bool isStable(const std::vector<double>& den) {
  for (Complex p : polynomialRoots(den))
    if (!damped(p)) return false;
  return true;
}

}  // namespace

Refinement refineSampled(const std::vector<double>& f, const std::vector<Complex>& h, const std::vector<double>& w,
                         std::vector<double> num, std::vector<double> den, double ts, int max_iterations,
                         double dc_gain) {
  const int nn = static_cast<int>(num.size()), nd = static_cast<int>(den.size()) - 1;
  const int q = nn + nd;
  const int p = static_cast<int>(f.size());
  const std::vector<double> num0 = num, den0 = den;
  auto model = [&](const Eigen::VectorXd& x, std::vector<double>* nu, std::vector<double>* de) {
    *nu = num0;
    *de = den0;
    for (int i = 0; i < nn; ++i) (*nu)[i] = num0[i] * (1.0 + x[i]);
    for (int l = 0; l < nd; ++l) (*de)[l + 1] = den0[l + 1] * (1.0 + x[nn + l]);
    if (dc_gain > 0.0) nu->back() = dc_gain * de->back();  // the DC gain held (its own parameter idle)
  };
  auto residual = [&](const Eigen::VectorXd& x, Eigen::VectorXd* r) {
    std::vector<double> nu, de;
    model(x, &nu, &de);
    if (!isStable(de)) return false;
    const xystage_driver::DiscreteStateSpace d =
        xystage_driver::DiscreteStateSpace::zeroOrderHold(xystage_driver::TransferFunction(nu, de), ts);
    r->resize(2 * p + q);
    for (int i = 0; i < p; ++i) {
      const Complex e = discreteFrequencyResponse(d, f[i], ts) / h[i] - 1.0;
      (*r)(2 * i) = w[i] * e.real();
      (*r)(2 * i + 1) = w[i] * e.imag();
    }
    r->tail(q) = std::sqrt(kRefinePenalty) * x;
    return r->allFinite();
  };
  Refinement out;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(q), r, r_try;
  if (!residual(x, &r)) {
    out.num = num;
    out.den = den;
    return out;
  }
  out.cost_before = r.squaredNorm();
  double lambda = 1e-3;
  constexpr double kStep = 1e-7;
  Eigen::MatrixXd jac(2 * p + q, q);
  for (int it = 0; it < max_iterations; ++it) {
    for (int c = 0; c < q; ++c) {
      Eigen::VectorXd xp = x;
      xp[c] += kStep;
      Eigen::VectorXd rp;
      if (!residual(xp, &rp)) {
        xp[c] = x[c] - kStep;
        residual(xp, &rp);
        jac.col(c) = (r - rp) / kStep;
      } else {
        jac.col(c) = (rp - r) / kStep;
      }
    }
    // The damped step as a least-squares problem [J; sqrt(lambda) D] step = [-r; 0] by QR, not through the normal
    // equations, whose condition number would be J's squared (J's columns span many decades here).
    const Eigen::VectorXd dnorm = jac.colwise().norm().transpose().cwiseMax(1e-300);
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Eigen::MatrixXd a(2 * p + 2 * q, q);
      a.topRows(2 * p + q) = jac;
      a.bottomRows(q) = (std::sqrt(lambda) * dnorm).asDiagonal();
      Eigen::VectorXd b = Eigen::VectorXd::Zero(2 * p + 2 * q);
      b.head(2 * p + q) = -r;
      const Eigen::VectorXd step = a.colPivHouseholderQr().solve(b);
      const Eigen::VectorXd xt = x + step;
      if (step.allFinite() && residual(xt, &r_try) && r_try.squaredNorm() < r.squaredNorm()) {
        const double gain = (r.squaredNorm() - r_try.squaredNorm()) / r.squaredNorm();
        x = xt;
        r = r_try;
        lambda = std::max(lambda / 3.0, 1e-12);
        improved = true;
        out.iterations = it + 1;
        if (gain < 1e-10) it = max_iterations;  // converged
      } else {
        lambda *= 4.0;
      }
    }
    if (!improved) break;
  }
  model(x, &out.num, &out.den);
  out.cost_after = r.squaredNorm();

  return out;
}

}  // namespace xystage_control::identification::fit_steps
