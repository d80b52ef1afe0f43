// control_bench: the controller's figures on the simulator (lockstep-equivalent manual pacing, fixed seed,
// all effects on): Table VI beside the paper, the 5 um step (Fig. 21), the 3 nm staircase (Fig. 20), the
// circles of Figs. 26-27 and the closed-loop cross-coupling of Table V, each as config/experiments.yaml defines it
// (the table experiment_suite runs through ROS). Not run by ctest.
//
//   control_bench [--seed N] [--crossover HZ] [--phase-margin DEG] [--back-calculation TT_S] [--experiments FILE]
//   control_bench --list-experiments [--experiments FILE]   # every request of the table, one line each
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "xystage_control/control/loop_design.h"
#include "xystage_control/testing/paper_experiments.h"
#include "xystage_control/testing/simulated_session.h"

using namespace xystage_control;
using xystage_driver::SimulatorConfig;

namespace {

constexpr double kUm = 1e6, kNm = 1e9;

TrajectoryRequest withMode(TrajectoryRequest r, ControllerMode mode) {
  r.mode = static_cast<int>(mode);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  SimulatorConfig sim;  // every effect on (hysteresis, creep, mismatch, noise, quantisation, saturation)
  GainDesign design;
  double tracking_time = 0.0;
  std::string table_path = defaultExperimentsFile();
  bool list_experiments = false;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--experiments") == 0 && has_value)
      table_path = argv[++i];
    else if (std::strcmp(argv[i], "--list-experiments") == 0)
      list_experiments = true;
    else if (std::strcmp(argv[i], "--seed") == 0 && has_value)
      sim.seed = std::strtoull(argv[++i], nullptr, 10);
    else if (std::strcmp(argv[i], "--crossover") == 0 && has_value)
      design.crossover_frequency = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--phase-margin") == 0 && has_value)
      design.phase_margin = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--back-calculation") == 0 && has_value) {
      design.anti_windup = AntiWindup::kBackCalculation;
      tracking_time = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: control_bench [--seed N] [--crossover HZ] [--phase-margin DEG] [--back-calculation TT_S] "
                   "[--experiments FILE] [--list-experiments]\n");
      return 2;
    }
  }
  ExperimentTable table;
  try {
    table = ExperimentTable::load(table_path);
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "control_bench: %s\n", error.what());
    return 2;
  }
  if (list_experiments) {  // read by the Python test that both sides read the same table
    for (const Experiment& e : table.experiments()) {
      std::printf("%s %s %s\n", e.label.c_str(), formatRequest(e.request).c_str(), formatLearning(e.learning).c_str());
      for (std::size_t k = 0; k < e.fallbacks.size(); ++k)
        std::printf("%s/fallback_%zu %s\n", e.label.c_str(), k + 1, formatRequest(e.fallbacks[k]).c_str());
    }
    return 0;
  }
  const double ts = sim.sample_period;
  PidParameterSet gains = defaultGainSet(sim.nominal, ts, design);
  for (int a = 0; a < 2; ++a) {
    PidGains g = gains[a].gains;
    g.tracking_time = tracking_time;
    gains[a] = PidParameters::make(g, ts);
  }
  const TrajectorySettings settings;
  const auto wall_start = std::chrono::steady_clock::now();
  std::uint64_t simulated_samples = 0;

  std::printf(
      "control_bench: simulator seed %llu, all effects on (mismatch, cross-coupling, hysteresis, creep,\n"
      "noise %.1f nm RMS, 16-bit DAC/ADC, saturation); Ts = %.0f us\n",
      static_cast<unsigned long long>(sim.seed), sim.noise.position_rms * kNm, ts * 1e6);
  std::printf("experiments: %s\n\n", table.path().c_str());
  {
    xystage_driver::SimulatedStage probe(sim);
    std::printf("true plant DC gains (mismatch): X %.4f um/V, Y %.4f um/V (nominal 3.715, 3.664)\n\n",
                probe.truePlant(0).dcGain() * kUm, probe.truePlant(1).dcGain() * kUm);
  }

  std::printf(
      "== Gains (PI, crossover %.0f Hz, PI zero for %.0f deg phase margin, %s anti-windup) and margins of the sampled "
      "loop ==\n",
      design.crossover_frequency, design.phase_margin,
      design.anti_windup == AntiWindup::kConditionalIntegration ? "conditional-integration" : "back-calculation");
  std::printf(
      "axis  kp [V/um]  ki [V/(um s)]  integral corner [Hz]  crossover [Hz]  phase margin [deg]  gain margin [dB] @ "
      "[Hz]  Ms\n");
  for (int a = 0; a < 2; ++a) {
    const LoopMargins m =
        computeMargins(gains[a], xystage_driver::DiscreteStateSpace::zeroOrderHold(sim.nominal[a], ts), ts);
    std::printf("%s     %8.3f   %12.1f   %19.1f   %13.1f   %17.1f   %14.1f @ %6.0f   %.2f\n", a == 0 ? "X" : "Y",
                gains[a].gains.kp / kUm, gains[a].gains.ki / kUm, gains[a].gains.ki / gains[a].gains.kp / (2 * M_PI),
                m.crossover_frequency, m.phase_margin, m.gain_margin, m.phase_crossover_frequency, m.peak_sensitivity);
  }

  std::printf("\n== Table VI: 5 um p-p sine on X, MTE / RMSTE (um), metrics after the settling cycles ==\n");
  std::printf("freq  controller             this stack: MTE     RMSTE    | paper: MTE   RMSTE   | window\n");
  const double paper[2][2][2] = {{{0.097, 0.0024}, {0.041, 0.000767}}, {{0.251, 0.074}, {0.096, 0.021}}};
  const char* const sine_labels[2][2] = {{"table6_sine_1hz_fb", "table6_sine_1hz_ffb"},
                                         {"table6_sine_10hz_fb", "table6_sine_10hz_ffb"}};
  for (int fi = 0; fi < 2; ++fi) {
    double mte[2], rms[2];
    const double f = table.at(sine_labels[fi][0]).request.frequency;
    for (int ci = 0; ci < 2; ++ci) {
      SimulatedSession session(sim, gains, settings);
      const auto o = session.move(table.at(sine_labels[fi][ci]).request);
      simulated_samples += o.result.samples_seen;
      mte[ci] = o.result.max_tracking_error[0];
      rms[ci] = o.result.rms_tracking_error[0];
      std::printf("%4.0f  %-21s  %9.4f  %9.6f    | %9.3f  %8.6f  | %.2f-%.2f s (%llu samples)\n", f,
                  ci == 0 ? "feedback" : "feedforward+feedback", mte[ci] * kUm, rms[ci] * kUm, paper[fi][ci][0],
                  paper[fi][ci][1], o.result.window_start, o.result.window_end,
                  static_cast<unsigned long long>(o.result.sample_count));
    }
    std::printf("      reduction by FF:      MTE %5.1f %%  RMSTE %5.1f %%   | paper: MTE %5.1f %%  RMSTE %5.1f %%\n",
                100 * (1 - mte[1] / mte[0]), 100 * (1 - rms[1] / rms[0]), 100 * (1 - paper[fi][1][0] / paper[fi][0][0]),
                100 * (1 - paper[fi][1][1] / paper[fi][0][1]));
  }

  {
    const TrajectoryRequest& hold = table.at("fig21_step_hold").request;
    const TrajectoryRequest& step = table.at("fig21_step_5um").request;
    std::printf("\n== %.0f um step on X (Fig. 21), FEEDBACK, from %.1f um (held %.1f s) to %.1f um ==\n",
                (step.target[0] - hold.target[0]) * kUm, hold.target[0] * kUm, hold.duration, step.target[0] * kUm);
    SimulatedSession session(sim, gains, settings);
    session.move(hold);
    const auto o = session.move(step);
    simulated_samples += o.result.samples_seen;
    const StepFigures& f = o.result.step[0];
    std::printf(
        "time constant %.2f ms (paper: < 15 ms), rise 10-90 %% %.2f ms, overshoot %.2f %%, 2 %% settling %.2f ms,\n"
        "steady-state error %.2f nm (mean over the last 10 %% of %.1f s)\n",
        f.time_constant * 1e3, f.rise_time * 1e3, f.overshoot * 100, f.settling_time * 1e3, f.steady_state_error * kNm,
        step.duration);
  }

  {
    const TrajectoryRequest& stairs = table.at("fig20_staircase_3nm").request;
    const auto dwell = static_cast<std::size_t>(std::lround(stairs.step_dwell / ts));
    std::printf("\n== %.0f nm staircase on X (Fig. 20), FEEDBACK, %lld steps of %.0f ms from %.1f um ==\n",
                stairs.step_height * kNm, static_cast<long long>(stairs.step_count), stairs.step_dwell * 1e3,
                stairs.target[0] * kUm);
    SimulatedSession session(sim, gains, settings);
    const auto o = session.move(stairs, true);
    simulated_samples += o.result.samples_seen;
    const auto levels = staircaseLevels(o.samples, o.move->approach_samples, dwell, stairs.step_count + 1);
    std::printf("level  mean position - first level [nm] (last %2.0f ms of each level)  increment [nm]  std [nm]\n",
                stairs.step_dwell / 2 * 1e3);
    for (std::size_t level = 0; level < levels.size(); ++level) {
      const double mean = levels[level].mean, base = levels[0].mean;
      std::printf("%5zu  %10.2f  %58s %6.2f  %8.2f\n", level, (mean - base) * kNm, "",
                  level == 0 ? 0.0 : (mean - levels[level - 1].mean) * kNm, levels[level].std_dev * kNm);
    }
    std::printf("MTE %.2f nm, RMSTE %.2f nm over the whole staircase (includes each 3 nm edge)\n",
                o.result.max_tracking_error[0] * kNm, o.result.rms_tracking_error[0] * kNm);
  }

  std::printf(
      "\n== Circles (Figs. 26-27), FF+FB; a rejected circle is followed by its fallbacks until one is accepted ==\n");
  std::printf(
      "label                 radius [um]  centre [um]   speed [um/s]  freq [Hz]  MTE x/y [nm]        RMSTE x/y [nm]    "
      "  contour max/RMS [nm]\n");
  for (const Experiment& e : table.experiments()) {
    if (e.report != "circle" || e.learns()) continue;  // ILC rows: ilc_bench learns them
    std::vector<TrajectoryRequest> tries{e.request};
    tries.insert(tries.end(), e.fallbacks.begin(), e.fallbacks.end());
    for (const TrajectoryRequest& c : tries) {
      SimulatedSession session(sim, gains, settings);
      const auto o = session.move(c);
      const double speed = c.speed > 0 ? c.speed : 2 * M_PI * c.amplitude * c.frequency;
      std::printf("%-20s  %10.1f  %5.1f,%5.1f  %12.1f  %9.2f  ", e.label.c_str(), c.amplitude * kUm, c.offset[0] * kUm,
                  c.offset[1] * kUm, speed * kUm, speed / (2 * M_PI * c.amplitude));
      if (!o.accepted) {
        std::printf("rejected: %s\n", o.why_not.c_str());
        continue;
      }
      simulated_samples += o.result.samples_seen;
      std::printf("%7.2f / %7.2f   %7.2f / %7.2f   %7.2f / %7.2f\n", o.result.max_tracking_error[0] * kNm,
                  o.result.max_tracking_error[1] * kNm, o.result.rms_tracking_error[0] * kNm,
                  o.result.rms_tracking_error[1] * kNm, o.result.max_contour_error * kNm,
                  o.result.rms_contour_error * kNm);
      break;
    }
  }

  {
    const TrajectoryRequest& coupling = table.at("table5_cross_coupling").request;
    std::printf("\n== Closed-loop cross-coupling X -> Y (Table V: 1.5 %%), %s, X %g Hz %s %.0f um p-p, Y held ==\n",
                coupling.mode == 1 ? "FB" : "FF+FB", coupling.frequency, shapeName(static_cast<Shape>(coupling.type)),
                2 * coupling.amplitude * kUm);
    SimulatedSession session(sim, gains, settings);
    const auto o = session.move(coupling, true);
    simulated_samples += o.result.samples_seen;
    const AxisArray pp = peakToPeak(o.samples, o.move->approach_samples + o.move->settling_samples);
    std::printf(
        "X p-p %.3f um, Y p-p %.2f nm (every sample): closed-loop coupling %.4f %% (open-loop model: -50 dB = 0.32 "
        "%%)\n",
        pp[0] * kUm, pp[1] * kNm, 100 * pp[1] / pp[0]);
  }

  std::printf(
      "\n== Feedforward alone (Eq. 40), 10 Hz 5 um p-p sine on X, simulator with the nonlinear effects and mismatch "
      "off ==\n");
  for (bool quantised : {false, true}) {
    SimulatorConfig ideal = SimulatorConfig::ideal();
    ideal.quantisation.enabled = quantised;
    SimulatedSession session(ideal, gains, settings);
    const auto o = session.move(withMode(table.at("table6_sine_10hz_fb").request, ControllerMode::kFeedforward));
    simulated_samples += o.result.samples_seen;
    std::printf("%-34s MTE %.3f nm, RMSTE %.3f nm  (bound: %s)\n",
                quantised ? "with 16-bit DAC and ADC:" : "without quantisation:", o.result.max_tracking_error[0] * kNm,
                o.result.rms_tracking_error[0] * kNm,
                quantised ? "ADC LSB/2 0.38 nm + DAC rounding through Gxx 0.28 nm"
                          : "start transient 12 um x exp(-12.7) = 0.04 nm");
  }
  std::printf("\n== Cost on this machine (wall clock, single thread) ==\n");
  {
    // The law's update() alone, FF+FB on both axes along a prepared 10 Hz circle-like sine, fed measurements from
    // the trajectory itself (no plant): what the 50 us loop pays for the controller.
    TrajectoryBuilder builder(settings, {InverseModel(sim.nominal[0], ts), InverseModel(sim.nominal[1], ts)});
    TrajectoryRequest r = table.at("table6_sine_10hz_ffb").request;
    r.axes = 3;
    r.cycles = 60;
    r.settling_cycles = 1;
    std::string why;
    const auto build_start = std::chrono::steady_clock::now();
    auto move = builder.build(r, AxisArray{20e-6, 20e-6}, &why);
    const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
    TrajectoryControlLaw law(gains, AxisArray{builder.inverse(0).dcGain(), builder.inverse(1).dcGain()},
                             ControllerMode::kFeedback);
    xystage_driver::Measurement m;
    m.position = {20e-6, 20e-6};
    law.starting(m, AxisArray{5.0, 5.0});
    law.play(move);
    xystage_driver::ControlOutput out;
    out.reference = m.position;
    const std::size_t n = move->totalSamples();
    double checksum = 0.0;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < n; ++k) {
      m.index = k;
      m.position = out.reference;  // perfect tracking: keeps the PID in its linear range
      law.update(m, ts, out);
      checksum += out.command[0];
    }
    const double update_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("TrajectoryControlLaw::update (2 axes, FF+FB): %.1f ns per sample over %zu samples (%.2f %% of Ts)\n",
                update_s / n * 1e9, n, 100.0 * update_s / n / ts);
    if (!(checksum > 0.0)) std::printf("(unexpected: no output)\n");
    std::printf(
        "TrajectoryBuilder::build of a %.1f s two-axis sine (feedforward by Eq. 40 for every sample): %.1f ms\n",
        n * ts, build_s * 1e3);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  std::printf("\nsimulated %.1f s of moves in %.1f s wall clock (incl. settling holds)\n", simulated_samples * ts,
              wall);
  return 0;
}
