// hysteresis_bench: Prandtl-Ishlinskii hysteresis compensation on the ROS-free simulator (issue 14 item 2), X axis.
// 1. Simulator defaults (every effect on), seeds 1-3: identify from a 0.01 Hz 0-10 V open-loop triangle (bias 5 V,
//    amplitude 5 V, 2 periods, the first a transient; recorded as the IDENTIFY goal records it), fit (hysteresis_fit.h,
//    G(0) of the nominal plant = config/plant.yaml), then the open-loop quasi-static loop width as a fraction of the
//    position range BEFORE (position vs voltage of that triangle) and AFTER (the inverse in front: the desired
//    effective-voltage triangle over the recorded range, position vs desired position), both on the second period.
// 2. The model fitted on seed 1 applied on seeds 2-3 (model mismatch: each seed has its own plant mismatch).
// 3. What is left: the loop width of a stage WITHOUT hysteresis (creep on; creep off = the plant's 2 Hz pole and the
//    noise alone), and AFTER on a simulator with creep off (identified there too).
// 4. Tracking (seed 1, the seed-1 model): 5 Hz 10 um p-p triangle (9 harmonics) and 10 Hz 5 um p-p sine of
//    Table VI, FEEDFORWARD alone and FF+FB, without and with compensation (SimulatedSession, the action's path).
// Usage: hysteresis_bench [--quick] [--write-runs DIR] (--quick: 0.1 Hz instead of 0.01 Hz, not the issue's
// measurement; --write-runs: seed 1's triangle run as run files DIR/x_triangle_5V.{yaml,csv}, for
// xystage_identify_hysteresis; 0.01 Hz gives a 400 MB CSV, --quick 40 MB).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "xystage_control/gain_design.h"
#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/identification/run_files.h"
#include "xystage_control/identification/simulated_run.h"
#include "xystage_control/simulated_session.h"

using namespace xystage_control::identification;
using xystage_driver::SimulatedStage;
using xystage_driver::SimulatorConfig;

namespace {
constexpr double kTs = 5e-5;
constexpr double kBias = 5.0;
constexpr double kAmplitude = 5.0;  // V: 0-10 V
double g_frequency = 0.01;          // Hz

ExcitationSpec triangleSpec() {
  ExcitationSpec s;
  s.kind = ExcitationKind::kTriangle;
  s.amplitude = kAmplitude;
  s.period = 1.0 / g_frequency;
  s.periods = 2;
  s.transient_periods = 1;
  return s;
}

SimulatorConfig defaults(std::uint64_t seed) {
  SimulatorConfig c;
  c.seed = seed;
  c.initial_voltage = {kBias, kBias};
  return c;
}

double dcGain(const SimulatorConfig& c) { return c.nominal[0].dcGain(); }

/// Loop width of the plain 0-10 V triangle (position vs voltage), second period.
double plainLoop(const SimulatorConfig& c, RunRecord* run_out = nullptr) {
  SimulatedStage stage(c);
  RunRecord run = simulateOpenLoopRun(stage, triangleSpec(), 0, {kBias, kBias});
  std::vector<double> u(run.u[0].begin(), run.u[0].end() - 1), y(run.y[0].begin() + 1, run.y[0].end());
  const double w = loopWidth(u, y, triangleSpec().periodSamples());
  if (run_out != nullptr) *run_out = std::move(run);
  return w;
}

/// The inverse in front: desired effective voltage d = the recorded v range as a triangle, u = inverse(d) clamped to
/// 0-10 V, position vs desired position (second period).
double compensatedLoop(const SimulatorConfig& c, const HysteresisFit& fit, double* clamped = nullptr) {
  const ExcitationSpec spec = triangleSpec();
  const Excitation e = generateExcitation(spec);
  const double g = dcGain(c);
  // The effective-voltage range the model gives over the identified input range: the same position range.
  const auto [v_lo, v_hi] = majorLoopRange(fit.model);
  const double mid = 0.5 * (v_lo + v_hi), half = 0.5 * (v_hi - v_lo);
  PlaySum inverse = inverseOperator(fit.model);
  inverse.settle(mid);
  SimulatedStage stage(c);
  std::string why;
  stage.open(&why);
  xystage_driver::DeviceReading reading;
  std::vector<double> d, y;
  d.reserve(e.samples.size());
  y.reserve(e.samples.size());
  double worst = 0.0;
  for (std::size_t k = 0; k <= e.samples.size(); ++k) {
    stage.read(reading);
    if (k > 0) y.push_back(reading.position[0]);
    if (k == e.samples.size()) break;
    const double desired = mid + half * e.samples[k] / kAmplitude;
    const double u = inverse.apply(desired);
    const double uc = std::min(10.0, std::max(0.0, u));
    worst = std::max(worst, std::abs(u - uc));
    stage.write({uc, kBias});
    d.push_back(desired * g);
  }
  if (clamped != nullptr) *clamped = worst;
  return loopWidth(d, y, spec.periodSamples());
}

struct Tracking {
  double mte = 0.0, rms = 0.0;
  bool ok = false;
};

Tracking track(const SimulatorConfig& c, const std::optional<HysteresisModel>& model,
               const xystage_control::TrajectoryRequest& r) {
  const xystage_control::PidParameterSet gains =
      xystage_control::defaultGainSet(c.nominal, kTs, xystage_control::GainDesign{});
  xystage_control::SimulatedSession session(c, gains, xystage_control::TrajectorySettings{}, kBias);
  session.setHysteresis(0, model);
  const auto o = session.move(r);
  Tracking t;
  t.ok = o.accepted;
  if (!o.accepted) std::printf("  (refused: %s)\n", o.why_not.c_str());
  t.mte = o.result.max_tracking_error[0];
  t.rms = o.result.rms_tracking_error[0];
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  std::string write_dir;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--quick") {
      g_frequency = 0.1;
    } else if (std::string(argv[i]) == "--write-runs" && i + 1 < argc) {
      write_dir = argv[++i];
    } else {
      std::fprintf(stderr, "usage: hysteresis_bench [--quick] [--write-runs DIR]\n");
      return 2;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("1. simulator defaults (every effect on), X axis: open-loop %.3g Hz triangle 0-10 V, 2 periods (the first a\n"
              "   transient); loop width = max gap between ascending and descending branches / position range\n\n",
              g_frequency);
  std::printf("seed | fit: plays  a0     RMS residual V (nm)  pred. after | loop width BEFORE | AFTER (inverse in front) | "
              "|u| clamped V\n");
  HysteresisFit seed1;
  for (std::uint64_t seed : {1, 2, 3}) {
    const SimulatorConfig c = defaults(seed);
    RunRecord run;
    const double before = plainLoop(c, &run);
    const HysteresisFit fit = fitHysteresisRun(run, dcGain(c));
    if (seed == 1) seed1 = fit;
    if (seed == 1 && !write_dir.empty()) writeRunFiles(run, write_dir + "/x_triangle_5V");
    double clamped = 0.0;
    const double after = compensatedLoop(c, fit, &clamped);
    std::printf("  %d  |       %2zu   %.4f  %.4g (%5.1f)          %6.3f %%   |      %6.3f %%     |     %6.3f %%             | "
                "%.3g\n",
                int(seed), fit.model.thresholds.size(), fit.model.gain, fit.rms_residual,
                fit.rms_residual * dcGain(c) * 1e9, 100 * fit.predicted_loop_width_after, 100 * before, 100 * after,
                clamped);
    if (seed == 1) std::printf("     | solver: %s, KKT violation %.2g\n", fit.solver.c_str(), fit.kkt_violation);
  }
  const double t1 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("\n2. model mismatch: the seed-1 model on seeds 2-3\n\nseed | AFTER with the seed-1 model\n");
  for (std::uint64_t seed : {2, 3}) std::printf("  %d  |     %6.3f %%\n", int(seed), 100 * compensatedLoop(defaults(seed), seed1));
  const double t2 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("\n3. what is left (seed 1): loop width of the plain triangle on a stage without hysteresis, and AFTER on a\n"
              "   simulator with creep off (identified there)\n\n");
  SimulatorConfig no_h = defaults(1);
  no_h.hysteresis.enabled = false;
  const double creep_and_pole = plainLoop(no_h);
  no_h.creep.enabled = false;
  const double pole = plainLoop(no_h);
  SimulatorConfig no_creep = defaults(1);
  no_creep.creep.enabled = false;
  RunRecord run_nc;
  const double before_nc = plainLoop(no_creep, &run_nc);
  const HysteresisFit fit_nc = fitHysteresisRun(run_nc, dcGain(no_creep));
  const double after_nc = compensatedLoop(no_creep, fit_nc);
  std::printf("no hysteresis, creep on:         %6.3f %%  (creep + 2 Hz pole + noise)\n", 100 * creep_and_pole);
  std::printf("no hysteresis, creep off:        %6.3f %%  (2 Hz pole + noise)\n", 100 * pole);
  std::printf("creep off: BEFORE %6.3f %%, AFTER %6.3f %% (fit RMS residual %.3g V)\n", 100 * before_nc, 100 * after_nc,
              fit_nc.rms_residual);
  const double t3 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("\n4. tracking, seed 1 (the seed-1 model), X axis, MTE / RMSTE nm\n\n"
              "experiment                          mode    | uncompensated    | compensated\n");
  xystage_control::TrajectoryRequest tri;
  tri.type = static_cast<int>(xystage_control::Shape::kTriangle);
  tri.axes = xystage_control::kAxisMaskX;
  tri.offset = {20.5e-6, 20.5e-6};
  tri.amplitude = 5e-6;
  tri.frequency = 5.0;
  tri.cycles = 10;
  tri.settling_cycles = 5;
  tri.harmonics = 9;
  xystage_control::TrajectoryRequest sine = tri;
  sine.type = static_cast<int>(xystage_control::Shape::kSine);
  sine.amplitude = 2.5e-6;
  sine.frequency = 10.0;
  sine.cycles = 15;
  sine.settling_cycles = 10;
  sine.harmonics = 0;
  const SimulatorConfig c1 = defaults(1);
  for (const auto& [name, request] : {std::pair<const char*, xystage_control::TrajectoryRequest>{"5 Hz 10 um p-p triangle", tri},
                                      std::pair<const char*, xystage_control::TrajectoryRequest>{"10 Hz 5 um p-p sine", sine}}) {
    for (const auto mode : {xystage_driver::ControllerMode::kFeedforward, xystage_driver::ControllerMode::kFeedforwardFeedback}) {
      xystage_control::TrajectoryRequest r = request;
      r.mode = static_cast<int>(mode);
      const Tracking plain = track(c1, std::nullopt, r), comp = track(c1, seed1.model, r);
      std::printf("%-34s  %-6s  | %7.1f / %6.1f  | %7.1f / %6.1f\n", name,
                  mode == xystage_driver::ControllerMode::kFeedforward ? "FF" : "FF+FB", plain.mte * 1e9,
                  plain.rms * 1e9, comp.mte * 1e9, comp.rms * 1e9);
    }
  }
  const double t4 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\nwall time: part 1 %.1f s, part 2 %.1f s, part 3 %.1f s, part 4 %.1f s, total %.1f s\n", t1, t2 - t1,
              t3 - t2, t4 - t3, t4);
  return 0;
}
