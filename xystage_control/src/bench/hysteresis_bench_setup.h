// What the parts of hysteresis_bench share: the simulator as the bench runs it, the identification run that
// stage_identify --excitation triangle plays, the fit it hands to xystage_identify_hysteresis, and a session whose
// builder compensates with given models. Bench code (a program layer), not a library.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "xystage_control/control/gain_design.h"
#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/testing/simulated_run.h"
#include "xystage_control/testing/simulated_session.h"

namespace hysteresis_bench {

constexpr double kTs = 5e-5;  ///< s, the loop's sample period
constexpr double kBias = 5.0; ///< V, where the stage rests and the identification triangle is centred

using Models = std::array<std::optional<xystage_control::hysteresis::HysteresisModel>, 2>;

/// Simulator defaults (every effect on), resting at kBias on both axes.
inline xystage_driver::SimulatorConfig simulatorDefaults(std::uint64_t seed) {
  xystage_driver::SimulatorConfig c;
  c.seed = seed;
  c.initial_voltage = {kBias, kBias};
  return c;
}

/// stage_identify --excitation triangle's run of one axis: a 0-10 V triangle (5 V about 5 V) of `period` s, two
/// periods, the first a transient (the tool's defaults: period 10 s).
inline xystage_control::identification::ExcitationSpec identificationTriangle(double period = 10.0) {
  xystage_control::identification::ExcitationSpec s;
  s.kind = xystage_control::identification::ExcitationKind::kTriangle;
  s.amplitude = 5.0;
  s.period = period;
  s.periods = 2;
  s.transient_periods = 1;
  return s;
}

/// The triangle runs of both axes on `c` (X then Y, each on a stage fresh from rest at kBias), fitted as
/// xystage_identify_hysteresis fits them (fitHysteresisRuns: output error through the nominal plants, a failed
/// axis kept apart).
inline xystage_control::identification::HysteresisFits identifyBothAxes(
    const xystage_driver::SimulatorConfig& c, const xystage_control::identification::HysteresisFitOptions& options = {},
    double period = 10.0) {
  std::vector<xystage_control::identification::RunRecord> runs;
  for (int a = 0; a < 2; ++a) {
    xystage_driver::SimulatedStage stage(c);
    runs.push_back(xystage_control::identification::simulateOpenLoopRun(stage, identificationTriangle(period), a,
                                                                         {kBias, kBias}));
    runs.back().name = a == 0 ? "x_triangle_5V" : "y_triangle_5V";
  }
  return xystage_control::identification::fitHysteresisRuns(runs, c.nominal, options);
}

/// The models of `fits` (an axis whose fit failed has none).
inline Models modelsOf(const xystage_control::identification::HysteresisFits& fits) {
  Models m;
  for (int a = 0; a < 2; ++a)
    if (fits.fits[a]) m[a] = fits.fits[a]->model;
  return m;
}

/// A stepped closed loop on `c` with the default gains, the builder compensating with `models` on `path`.
inline std::unique_ptr<xystage_control::SimulatedSession> compensatedSession(
    const xystage_driver::SimulatorConfig& c, const Models& models, const xystage_control::TrajectorySettings& settings,
    xystage_control::HysteresisPath path = xystage_control::HysteresisPath::kFeedforward) {
  const xystage_control::PidParameterSet gains =
      xystage_control::defaultGainSet(c.nominal, kTs, xystage_control::GainDesign{});
  auto s = std::make_unique<xystage_control::SimulatedSession>(c, gains, settings, kBias);
  for (int a = 0; a < 2; ++a) s->setHysteresis(a, models[a]);
  s->setHysteresisPath(path);
  return s;
}

struct TableOptions {
  bool sines = true;                 ///< sines as well as triangles
  double rate = 0.0;                 ///< Hz, that rate only (0: every rate)
  std::vector<std::string> without;  ///< simulator effects switched off: creep, hysteresis, mismatch, noise
  /// The inverse on the whole command (feedforward + the PID's output), not on the feedforward alone.
  bool whole_command = false;
};
/// Part "table": the compensation table (hysteresis_table.cpp). Returns the process exit code.
int compensationTable(const std::vector<std::uint64_t>& seeds, const TableOptions& options);
/// Part "robustness": identification + bar on every seed (hysteresis_robustness.cpp). Exit 0 when all pass.
int robustness(const std::vector<std::uint64_t>& seeds);

}  // namespace hysteresis_bench
