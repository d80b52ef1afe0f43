// Frequency-response estimation from the recorded samples of identification runs. ROS-free.
//
// One run excites one axis (open loop: its voltage; closed loop: its reference) and records u_x, u_y (V) and
// y_x, y_y (m) at Ts. Every signal s is referred to the run's REFERENCE signal r (open loop: the excited input
// u itself; closed loop: the excited reference), T_s = S_rs / S_rr, and the plant column of the excited input is
// G_b = T_yb / T_u (open loop: the ordinary ratio; closed loop: the indirect method, G = S_ry / S_ru, unbiased by
// the feedback because the noise is uncorrelated with r). Two runs (x and y excited, same grid) give the 2x2
// plant G = [T_y(run x) T_y(run y)] [T_u(run x) T_u(run y)]^-1, which in open loop (the other input constant)
// is the two columns' ratios and in closed loop also removes the other loop's reaction.
//
// Estimators:
// - periodic (multisine, square): DFT at the excited bins of every period after the transient ones, averaged;
//   no leakage (exact bins of a steady-state periodic response); the spread across periods gives the
//   coherence and the standard deviation of the estimate;
// - H1 Welch (PRBS, swept sine): Hann-windowed segments (default: one period long) with 50 % overlap, cross and
//   auto spectra averaged, at log-spaced bins of the segment in [f_min, f_max].
#pragma once

#include <array>
#include <complex>
#include <string>
#include <vector>

#include "xystage_control/trajectory/excitation.h"

namespace xystage_control::identification {

using Complex = std::complex<double>;

/// One identification run: the run file's YAML and CSV (run_files.h), SI units.
struct RunRecord {
  std::string name;
  int excited_axis = 0;                      ///< 0 = x, 1 = y
  bool closed_loop = false;
  double amplitude = 0.0;                    ///< V open loop, m closed loop
  std::array<double, 2> bias{0.0, 0.0};      ///< V, open loop
  ExcitationSpec excitation;
  std::array<std::vector<double>, 2> u, y;   ///< V, m; sample 0 = the excitation's sample 0
  std::array<std::vector<double>, 2> r;      ///< m, closed loop only (empty open loop)
};

struct EstimationOptions {
  std::size_t welch_segment = 0;  ///< samples per Welch segment; 0: one period
  double welch_overlap = 0.5;     ///< fraction of a segment
};

/// What one run gives, referred to its reference r (see above), at `frequency`.
struct RunResponse {
  int excited_axis = 0;
  bool closed_loop = false;
  double amplitude = 0.0;
  std::string method;                         ///< "periodic: 3 periods averaged" or "H1 Welch: 7 Hann segments"
  std::vector<double> frequency;              ///< Hz
  std::array<std::vector<Complex>, 2> to_u;   ///< T_u of both inputs (open loop: 1 on the excited axis)
  std::array<std::vector<Complex>, 2> to_y;   ///< T_y of both outputs
  std::array<std::vector<double>, 2> coherence;     ///< gamma^2 between r and y_b, 0..1
  std::array<std::vector<double>, 2> relative_std;  ///< standard deviation of G_b / |G_b| (0 with one period)
  int averages = 0;                           ///< periods or segments averaged

  /// G_b of the excited input, T_yb / T_u(excited): output b per excited input.
  std::vector<Complex> column(int output) const;
};

/// Estimates one run. Throws std::invalid_argument naming what is wrong (too few samples for the excitation's
/// periods, columns of different lengths, a closed-loop run without r).
RunResponse estimateRun(const RunRecord& run, const EstimationOptions& options = EstimationOptions{});

/// The 2x2 plant on one frequency grid: g[out][in] (m/V), from an x-excited and a y-excited run.
struct PlantResponse {
  std::vector<double> frequency;                                  ///< Hz
  std::array<std::array<std::vector<Complex>, 2>, 2> g;           ///< g[out][in]
  std::array<std::array<std::vector<double>, 2>, 2> coherence;    ///< of y_out in the run exciting `in`
  std::array<std::array<std::vector<double>, 2>, 2> relative_std;
  std::string method;
};

/// Throws std::invalid_argument unless run_x excites x, run_y excites y and both have the same frequency grid
/// (the same excitation band and period).
PlantResponse combineRuns(const RunResponse& run_x, const RunResponse& run_y);

}  // namespace xystage_control::identification
