// Parametric continuous-time fit of a measured frequency response. ROS-free.
//
// Model: G(s) = (b_m s^m + ... + b_0) / (s^n + a_{n-1} s^{n-1} + ... + a_0), monic denominator, the orders of
// config/plant.yaml by default (m = 3, n = 4). Method: Sanathanan-Koerner iterations on Eigen least squares,
//   minimise sum_i w_i^2 |N(s_i) - H_i D(s_i)|^2 / |D_{k-1}(s_i)|^2,
// started from Levy's linearisation (D_{-1} = 1), in s normalised by the highest fitted frequency (columns
// scaled to unit norm) for conditioning. w_i = 1 / |H_i| (relative error: the data span 60 dB) times
// sqrt(gamma^2 / (1 - gamma^2)) capped (coherence weighting); points below min_coherence are left out.
//
// ZOH: the data come from a sampled loop, H = G_d(e^{j w Ts}) of the ZOH-discretised plant, and the file's plant
// is continuous. The measured response is corrected before the continuous fit: first by the half-sample delay
// e^{+j w Ts / 2}, then (zoh_iterations times) by the exact ratio G_k(j w) / G_k,d(e^{j w Ts}) of the previous
// fit, then a Levenberg-Marquardt refinement of the continuous coefficients on the sampled-domain error
// |G_d(e^{j w Ts}) / H - 1| with G_d the exact ZOH discretisation of the candidate: the continuous G whose ZOH
// discretisation matches the data (delay, sinc droop and the aliasing of its part above the band, which the
// correction iterations alone pin down only slowly because data up to 2 kHz barely determine the 10 kHz pair).
#pragma once

#include <complex>
#include <stdexcept>
#include <string>
#include <vector>

#include "xystage_driver/linear_plant.h"

namespace xystage_control::identification {

/// A fit that cannot be used (unstable, improper, too few points): what() says which and why.
class FitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FitOptions {
  int numerator_order = 3;
  int denominator_order = 4;
  int iterations = 40;          ///< Sanathanan-Koerner iterations at most
  double tolerance = 1e-10;     ///< relative change of the denominator that ends them
  double min_coherence = 0.5;   ///< gamma^2 below: the point is not fitted
  double sample_period = 5e-5;  ///< s, of the loop that measured the data (ZOH correction)
  bool zoh_correction = true;
  int zoh_iterations = 2;       ///< passes of the exact correction after the half-sample one
  int refine_iterations = 30;   ///< sampled-domain Levenberg-Marquardt steps at most (0: none)
  double report_min = 1.0, report_max = 2000.0;  ///< Hz, band of the max errors
  /// A pole slower than this fraction of the lowest fitted angular frequency is not determined by the data (on the
  /// simulator's defaults the hysteresis and the creep bend the lowest lines and the free fit puts a pole near the
  /// origin, DC gain ~1e7 um/V): the fit is then redone with its DC gain held at the data's low-frequency asymptote
  /// (the DC gain of a first-order model of the lowest decade); if a pole is still below, that fit is kept with
  /// FitResult::slow_pole_warning and a WARNING in its summary. 0: no check.
  double min_pole_fraction = 0.2;
  /// Above either max error (in the report band) the fit is kept with FitResult::quality_warning and a WARNING in its
  /// summary: on the simulator's defaults a 1 V wide-band run fits with 66 % / 63 deg (the hysteresis is not linear).
  double warn_magnitude_error = 10.0;  ///< %
  double warn_phase_error = 10.0;      ///< deg
};

struct FitResult {
  xystage_driver::TransferFunction model{{0.0}, {1.0}};  ///< m/V, continuous
  std::vector<double> frequency;       ///< Hz, every data point
  std::vector<std::complex<double>> data;  ///< the measured response after the ZOH correction (continuous equivalent)
  std::vector<bool> used;              ///< fitted (coherence high enough)
  std::vector<double> magnitude_error; ///< %, 100 (|G(jw)| / |data| - 1)
  std::vector<double> phase_error;     ///< deg, angle G(jw) - angle data, wrapped to (-180, 180]
  double max_magnitude_error = 0.0;    ///< %, max |.| over used points in [report_min, report_max]
  double max_phase_error = 0.0;        ///< deg, the same
  /// Against the MEASURED response as estimated (the sampled loop's, not the ZOH-corrected data above): the ZOH
  /// discretisation of the model over the raw estimate, G_d(e^{j w Ts}) / H - 1, over the used points in
  /// [report_min, report_max]: its RMS weighted by the coherence gamma^2 (%), and the largest magnitude (%) and
  /// phase (deg) errors. This is what says whether the model explains the data.
  double measured_weighted_error = 0.0;      ///< %, sqrt(sum g2 |.|^2 / sum g2)
  double measured_max_magnitude_error = 0.0; ///< %
  double measured_max_phase_error = 0.0;     ///< deg
  std::vector<std::complex<double>> poles, zeros;  ///< rad/s
  int sk_iterations = 0;               ///< of the last fit
  int refine_iterations = 0;           ///< sampled-domain refinement steps taken
  int reflected_poles = 0;             ///< SK poles unstable or undamped (< 1e-4), mirrored and damped (numerator refit)
  double dc_anchor = 0.0;              ///< m/V, the DC gain the fit was held at (0: free fit)
  std::string dc_note;                 ///< why it was held (empty: free fit)
  bool quality_warning = false;        ///< max error above FitOptions::warn_magnitude_error / warn_phase_error
  bool slow_pole_warning = false;      ///< held, and a pole is still below min_pole_fraction x the lowest frequency
  std::string summary;                 ///< "order 3/4, 12 SK iterations, stable (slowest pole -12.7 rad/s), proper"
};

/// Fits `response` (m/V at `frequency` Hz, raw from the sampled loop) with `coherence` (0..1, same length).
/// A pole below min_pole_fraction x the lowest fitted angular frequency: refit with the DC gain held (see
/// FitOptions::min_pole_fraction), kept with a warning when that does not help either.
/// SK poles with Re >= 0 are reflected into the left half-plane and the numerator refitted (FitResult::reflected_poles).
/// Throws FitError when fewer points than unknowns have enough coherence, or the fit still has a pole with Re >= 0
/// (unstable) or is improper (numerator_order > denominator_order) or not finite; std::invalid_argument for
/// mismatched lengths or orders < 0.
FitResult fitTransferFunction(const std::vector<double>& frequency, const std::vector<std::complex<double>>& response,
                              const std::vector<double>& coherence, const FitOptions& options = FitOptions{});

/// Roots of a polynomial (coefficients highest power first), from the companion matrix.
std::vector<std::complex<double>> polynomialRoots(const std::vector<double>& coefficients);

/// A coupling level as config/plant.yaml states it: the median over the points with coherence >= min_coherence of
/// 20 log10 |cross / direct| (dB). NaN when no point qualifies.
double couplingLevelDb(const std::vector<std::complex<double>>& cross, const std::vector<std::complex<double>>& direct,
                       const std::vector<double>& coherence, double min_coherence);

}  // namespace xystage_control::identification
