// The three steps of one transfer-function fit (fit.cpp's fitOnce), private to identification/: Sanathanan-Koerner
// iterations from Levy's start in the normalised variable, the reflection of the poles SK leaves unstable or
// undamped, and the output-error refinement in the sampled domain.
#pragma once

#include <complex>
#include <vector>

#include <Eigen/Dense>

namespace xystage_control::identification::fit_steps {

using Complex = std::complex<double>;

/// True when the damping ratio -Re p / |p| of pole p is at least 1e-4: a pole closer to the imaginary axis is no
/// plant's (an undamped resonance), and counts as unstable.
bool damped(Complex p);

/// Coefficients in the normalised variable sigma = s / w0: b (b_0 first), a (a_0 first, monic s^n left out).
struct ScaledModel {
  Eigen::VectorXd b, a;
  Complex num(Complex s) const {
    Complex v(0, 0);
    for (int j = int(b.size()) - 1; j >= 0; --j) v = v * s + b[j];
    return v;
  }
  Complex den(Complex s) const {
    Complex v(1, 0);
    for (int l = int(a.size()) - 1; l >= 0; --l) v = v * s + a[l];
    return v;
  }
};

/// Sanathanan-Koerner iterations from Levy's start on points (s_i, h_i, w_i) in the normalised variable: numerator
/// order m, denominator order n; dc > 0 holds the DC gain there. *used_iterations: how many ran.
ScaledModel sanathananKoerner(const std::vector<Complex>& s, const std::vector<Complex>& h,
                              const std::vector<double>& w, int m, int n, int iterations, double tolerance, double dc,
                              int* used_iterations);

/// Moves the poles of *model that are unstable or undamped into the left half-plane (mirrored and damped) and refits
/// the numerator, when that fits the points about as well (fit_steps.cpp says why and when). Returns the number of
/// poles moved (0: the model is unchanged).
int reflectUnstablePoles(ScaledModel* model, const std::vector<Complex>& s, const std::vector<Complex>& h,
                         const std::vector<double>& w, int m, int n, double dc);

/// What the sampled-domain refinement returns: the refined coefficients (highest power first) and its costs.
struct Refinement {
  std::vector<double> num, den;
  int iterations = 0;
  double cost_before = 0.0, cost_after = 0.0;
};

/// Output-error refinement in the sampled domain (Levenberg-Marquardt, fit_steps.cpp) of the continuous candidate
/// num / den on the points (f_i Hz, h_i, w_i) at the sample period ts; dc_gain > 0 holds its DC gain.
Refinement refineSampled(const std::vector<double>& f, const std::vector<Complex>& h, const std::vector<double>& w,
                         std::vector<double> num, std::vector<double> den, double ts, int max_iterations,
                         double dc_gain);

}  // namespace xystage_control::identification::fit_steps
