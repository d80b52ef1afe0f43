// Identifying the Prandtl-Ishlinskii model (prandtl_ishlinskii.h) from a recorded open-loop quasi-static loop, and
// its file hysteresis.yaml. ROS-free, not real-time.
//
// The fit: the effective voltage v = position / G(0) (G(0) of the plant file) against the input u. The play
// thresholds are a fixed grid r_j = j U / (2 (plays + 1)), j = 1..plays, U = the recorded input range (a play with
// r >= U / 2 never moves over that range: it would only add to the offset); a0 and the weights are the
// non-negative least-squares solution (NLopt's bound-constrained L-BFGS on the normal equations of the centred,
// column-scaled regressors; the offset c follows from the means). Only samples after the input has visited both
// ends of its range (counted from sample 0, the transient included) are fitted: from there on every play's state is set by the data, not by its unknown start.
//
// Output error through the plant's dynamics (fitHysteresisRun with the plant): the stage is u -> H -> G, and the
// feedforward that uses the model is u = H^-1(G^-1 r). So each regressor (u, each play's output, the constant) is
// passed through D = G_d / G(0), the ZOH-discretised plant at unit DC gain, before the least squares, and the model is
// H alone. Without D (v against u directly) a run fast enough for G's slow pole to lag (Eq. (37)'s 2 Hz pole: 3.2 %
// of the range at 0.1 Hz) fits that lag into H as extra loop width, and the feedforward then cancels it twice.
// Nothing is inverted: the data are used as recorded, and D is causal (no periodicity or noise amplification).
//
// hysteresis.yaml (beside plant.yaml; SI units):
//   hysteresis:
//     x:                      # and/or y: at least one axis
//       gain: 0.64            # a0, effective V per V, > 0
//       offset: 0.0           # c, V
//       input_min: 0.0        # V, the range identified over
//       input_max: 10.0       # V
//       thresholds: [...]     # r_i, V, > 0, strictly ascending (at most 64)
//       weights: [...]        # w_i, effective V per V, >= 0, one per threshold
//       plant_dc_gain: 3.7e-6 # m/V, G(0) of the plant fitted against (optional; the controller refuses a file
//                             # whose G(0) is more than 1 % from its own plant's: the model is in that plant's volts)
//       rms_residual: 0.01    # V, the fit's RMS residual (informational, optional)
//       source: "..."         # what it was identified from (informational, optional)
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "xystage_control/identification/estimation.h"
#include "xystage_control/hysteresis/prandtl_ishlinskii.h"
#include "xystage_driver/linear_plant.h"

namespace xystage_control::identification {

struct HysteresisFitOptions {
  int plays = 20;                 ///< thresholds on the grid above (1..PlaySum::kMaxPlays)
  std::size_t max_rows = 40000;   ///< fitted samples at most (evenly strided; the plays run on every sample)
  double min_gain = 0.05;         ///< lower bound of a0 (effective V per V): the inverse's 1 / a0 stays bounded
};

struct HysteresisFit {
  hysteresis::HysteresisModel model;
  double rms_residual = 0.0;     ///< V (effective), over the fitted samples
  double max_residual = 0.0;     ///< V
  double loop_width_before = 0.0;            ///< of v against u, fraction of v's range (loopWidth)
  double predicted_loop_width_after = 0.0;   ///< of v against the model's output: what compensation would leave
  std::size_t first_sample = 0;  ///< first fitted sample
  std::size_t rows = 0;          ///< samples fitted
  std::string solver;            ///< NLopt's algorithm and result
  bool through_dynamics = false; ///< output error through the plant's dynamics (else static)
  double kkt_violation = 0.0;    ///< largest violation of the NNLS optimality conditions (scaled gradient)
};

/// Fits u (V) -> v (effective V) from sample `first` on (and not before the input has swept its range). With
/// `dynamics` (unit DC gain; see above) v[k] is D[H[u]][k], else H[u][k]. Throws std::invalid_argument when the data
/// cannot give a model (too short, no input range, a dynamics whose DC gain is not 1); when L-BFGS fails it retries
/// with MMA, else keeps the better feasible point of its last and its start (HysteresisFit::solver says which).
HysteresisFit fitHysteresis(const std::vector<double>& u, const std::vector<double>& v, std::size_t first = 0,
                            const HysteresisFitOptions& options = {},
                            const xystage_driver::DiscreteStateSpace* dynamics = nullptr);

/// The same on an open-loop run (run_files.h), static: its excited axis, v = y / dc_gain, y one sample later than u
/// (the loop reads y[k] before it writes u[k]), the run's transient periods left out. Right only for a run slow
/// enough that the plant's lag is negligible (0.01 Hz). Throws std::invalid_argument for a closed-loop run.
HysteresisFit fitHysteresisRun(const RunRecord& run, double dc_gain, const HysteresisFitOptions& options = {});
/// Output error through the plant (what xystage_identify_hysteresis does): the run's axis, v = y / G(0), u and y
/// as recorded (D's own sample of delay is the loop's), D = ZOH(plant, the run's sample period) / G(0). Any triangle
/// rate.
HysteresisFit fitHysteresisRun(const RunRecord& run, const xystage_driver::TransferFunction& plant,
                               const HysteresisFitOptions& options = {});
/// The Hammerstein pre-transform (the stage is u -> H -> G): the run with each axis's recorded input u replaced by
/// the model's effective voltage v = H(u) (plays settled at the run's first input; an axis without a model keeps u).
/// Estimating the result divides by V instead of U, so its response is Y / V = G, the linear plant behind the
/// hysteresis, which the feedforward inverts before the hysteresis inverse (u = H^-1(G^-1 r)). Throws
/// xystage_params::ConfigError for an invalid model.
RunRecord throughHysteresis(const RunRecord& run,
                            const std::array<std::optional<hysteresis::HysteresisModel>, 2>& models);
/// The models of several triangle runs, one per axis (what xystage_identify_hysteresis writes): a fit that fails on one
/// axis (an optimiser failure, a run that cannot give a model) does not lose the other axis's model; `failures` says
/// which axis failed and why.
struct HysteresisFits {
  std::array<std::optional<HysteresisFit>, 2> fits;
  std::array<std::string, 2> sources;  ///< the run each model comes from
  std::array<std::string, 2> failures; ///< why an axis has no model (empty: fitted, or no run of it)
};
/// Fits each run (fitHysteresisRun through plants[its axis]). Throws std::invalid_argument for two runs of one axis
/// (both are named); a run's fit failure is recorded in `failures`, not thrown.
HysteresisFits fitHysteresisRuns(const std::vector<RunRecord>& runs,
                                 const std::array<xystage_driver::TransferFunction, 2>& plants,
                                 const HysteresisFitOptions& options = {});
/// D = ZOH(plant, sample_period) scaled to a DC gain of 1.
xystage_driver::DiscreteStateSpace unitDcGainDynamics(const xystage_driver::TransferFunction& plant,
                                                      double sample_period);

/// The effective voltages at the turning points of the model's major loop between input_min and input_max (the
/// range a compensated move can ask for without driving the input outside the identified range).
std::array<double, 2> majorLoopRange(const hysteresis::HysteresisModel& model);

/// The file's text (schema above); `sources[a]` is written as the axis's source.
std::string hysteresisYaml(const std::array<std::optional<HysteresisFit>, 2>& fits,
                           const std::array<std::string, 2>& sources = {});
/// Reads hysteresis.yaml. Throws std::invalid_argument "<file>: hysteresis/x/weights[3]: must be >= 0 ..." naming
/// the key that is missing or wrong; a file with neither axis is refused too.
std::array<std::optional<hysteresis::HysteresisModel>, 2> readHysteresisFile(const std::string& path);

}  // namespace xystage_control::identification
