// hysteresis_bench: Prandtl-Ishlinskii hysteresis compensation on the ROS-free simulator, one axis.
// 1. Simulator defaults (every effect on), seeds 1-3: identify from a 0.01 Hz 0-10 V open-loop triangle (bias 5 V,
//    amplitude 5 V, 2 periods, the first a transient; recorded as the IDENTIFY goal records it), fit (hysteresis_fit.h,
//    output error through the nominal plant = config/plant.yaml, as xystage_identify_hysteresis does), then the
//    open-loop quasi-static loop width as a fraction of the position range:
//      BEFORE: position against voltage of that triangle (second period);
//      FF, FF+H: the action's FEEDFORWARD triangle at the same rate (the suite's goal hyst_open_loop_triangle: 32 um
//        p-p around 18.6 um, 9 harmonics, 1 settling + 2 cycles; SimulatedSession, the controller's path), position
//        against reference over the metric window, without and with the model's inverse in front (u = H^-1(G^-1 r));
//      FF+H static: the same with the model of the static fit (v = y / G(0) against u, no dynamics): at 0.1 Hz that
//        fit holds the 2 Hz pole's lag, which the feedforward's G^-1 then cancels a second time.
// 2. The model fitted on seed 1 applied on seeds 2-3 (model mismatch: each seed has its own plant mismatch).
// 3. What is left: the loop width of a stage WITHOUT hysteresis (creep on; creep off = the plant's 2 Hz pole and the
//    noise alone), and FF+H on a simulator with creep off (identified there too).
// 4. Tracking (seed 1, the seed-1 model): 5 Hz 10 um p-p triangle (9 harmonics) and 10 Hz 5 um p-p sine of
//    Table VI, FEEDFORWARD alone and FF+FB, without and with compensation (SimulatedSession, the action's path).
// Usage: hysteresis_bench [--quick] [--axis x|y] [--plays N] [--write-runs DIR] (--quick: 0.1 Hz instead of 0.01 Hz,
// the suite's rate; --plays: of the fit (default 20); --write-runs: seed 1's triangle run as run files DIR/<axis>_triangle_5V.{yaml,csv}, for
// xystage_identify_hysteresis; 0.01 Hz gives a 400 MB CSV, --quick 40 MB).
// Or one of two other parts alone (hysteresis_bench_setup.h):
//   hysteresis_bench --table [SEEDS] [--triangles-only] [--rate F] [--without creep|hysteresis|mismatch|noise]...:
//     the compensation table over 0.01-10 Hz, FF and FF+FB, X and Y, each seed with its own identified model
//     (default seeds 1,2; --rate: that rate only; --without: that simulator effect off; --whole-command: the
//     inverse on feedforward + the PID's output, not on the feedforward alone; hysteresis_table.cpp);
//   hysteresis_bench --robustness SEEDS: stage_identify --excitation triangle replayed on each seed and the < 1 %
//     bar checked per axis (hysteresis_robustness.cpp); exit 1 when an axis fails.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "xystage_control/control/gain_design.h"
#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/identification/run_files.h"
#include "xystage_control/testing/simulated_run.h"
#include "xystage_control/testing/simulated_session.h"
#include "hysteresis_bench_setup.h"

using namespace xystage_control::hysteresis;
using namespace xystage_control::identification;
using xystage_driver::SimulatedStage;
using xystage_driver::SimulatorConfig;

namespace {
constexpr double kTs = 5e-5;
constexpr double kBias = 5.0;
constexpr double kAmplitude = 5.0;  // V: 0-10 V
double g_frequency = 0.01;          // Hz
int g_axis = 0;
HysteresisFitOptions g_fit;  // --plays

ExcitationSpec triangleSpec(double frequency) {
  ExcitationSpec s;
  s.kind = ExcitationKind::kTriangle;
  s.amplitude = kAmplitude;
  s.period = 1.0 / frequency;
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

double dcGain(const SimulatorConfig& c) { return c.nominal[g_axis].dcGain(); }

/// What xystage_identify_hysteresis fits: output error through the nominal plant.
HysteresisFit fitDynamic(const RunRecord& run, const SimulatorConfig& c) {
  return fitHysteresisRun(run, c.nominal[g_axis], g_fit);
}

/// Loop width of the plain 0-10 V triangle (position vs voltage), second period.
double plainLoop(const SimulatorConfig& c, double frequency, RunRecord* run_out = nullptr) {
  SimulatedStage stage(c);
  RunRecord run = simulateOpenLoopRun(stage, triangleSpec(frequency), g_axis, {kBias, kBias});
  std::vector<double> u(run.u[g_axis].begin(), run.u[g_axis].end() - 1), y(run.y[g_axis].begin() + 1, run.y[g_axis].end());
  const double w = loopWidth(u, y, triangleSpec(frequency).periodSamples());
  if (run_out != nullptr) *run_out = std::move(run);
  return w;
}

std::unique_ptr<xystage_control::SimulatedSession> session(const SimulatorConfig& c,
                                                           const std::optional<HysteresisModel>& model) {
  const xystage_control::PidParameterSet gains =
      xystage_control::defaultGainSet(c.nominal, kTs, xystage_control::GainDesign{});
  xystage_control::TrajectorySettings settings;
  settings.max_duration = 400.0;  // s: a 0.01 Hz triangle of 3 periods and its approach
  auto s = std::make_unique<xystage_control::SimulatedSession>(c, gains, settings, kBias);
  s->setHysteresis(g_axis, model);
  return s;
}

/// The action's FEEDFORWARD triangle at the bench's rate (the suite's hyst_open_loop_triangle), position against
/// reference over the metric window; -1 when the move is refused (printed).
double feedforwardLoop(const SimulatorConfig& c, const std::optional<HysteresisModel>& model, double frequency) {
  xystage_control::TrajectoryRequest r;
  r.type = static_cast<int>(xystage_control::Shape::kTriangle);
  r.mode = static_cast<int>(xystage_driver::ControllerMode::kFeedforward);
  r.axes = g_axis == 0 ? xystage_control::kAxisMaskX : xystage_control::kAxisMaskY;
  r.offset = {18.6e-6, 18.3e-6};
  r.amplitude = 16e-6;
  r.frequency = frequency;
  r.cycles = 2;
  r.settling_cycles = 1;
  r.harmonics = 9;
  const auto o = session(c, model)->move(r, true);
  if (!o.accepted) {
    std::printf("  (refused: %s)\n", o.why_not.c_str());
    return -1.0;
  }
  const xystage_control::PreparedTrajectory& t = *o.move;
  const std::uint64_t first = static_cast<std::uint64_t>(t.start_index.load()) + t.approach_samples;
  const std::uint64_t begin = first + t.settling_samples, end = first + t.properSamples() - t.trailing_samples;
  std::vector<double> ref, pos;
  for (const xystage_driver::Sample& x : o.samples) {
    if (x.index < begin || x.index >= end) continue;
    ref.push_back(x.reference[g_axis]);
    pos.push_back(x.position[g_axis]);
  }
  return loopWidth(ref, pos);
}

struct Tracking {
  double mte = 0.0, rms = 0.0;
  bool ok = false;
};

Tracking track(const SimulatorConfig& c, const std::optional<HysteresisModel>& model,
               const xystage_control::TrajectoryRequest& r) {
  const auto o = session(c, model)->move(r);
  Tracking t;
  t.ok = o.accepted;
  if (!o.accepted) std::printf("  (refused: %s)\n", o.why_not.c_str());
  t.mte = o.result.max_tracking_error[g_axis];
  t.rms = o.result.rms_tracking_error[g_axis];
  return t;
}

/// "31-40" or "1,2,5" -> seeds; empty when malformed.
std::vector<std::uint64_t> parseSeeds(const std::string& text) {
  std::vector<std::uint64_t> seeds;
  const std::size_t dash = text.find('-');
  char* end = nullptr;
  if (dash != std::string::npos) {
    const unsigned long long lo = std::strtoull(text.c_str(), &end, 10);
    const unsigned long long hi = std::strtoull(text.c_str() + dash + 1, &end, 10);
    if (*end != '\0' || lo > hi || hi - lo > 1000) return {};
    for (unsigned long long s = lo; s <= hi; ++s) seeds.push_back(s);
    return seeds;
  }
  std::size_t at = 0;
  while (at < text.size()) {
    const unsigned long long s = std::strtoull(text.c_str() + at, &end, 10);
    if (end == text.c_str() + at) return {};
    seeds.push_back(s);
    at = static_cast<std::size_t>(end - text.c_str());
    if (at < text.size() && text[at++] != ',') return {};
  }
  return seeds;
}

}  // namespace

int main(int argc, char** argv) {
  std::string write_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--table" || arg == "--robustness") {
      const bool has_seeds = i + 1 < argc && argv[i + 1][0] != '-';
      const std::vector<std::uint64_t> seeds =
          has_seeds ? parseSeeds(argv[i + 1]) : std::vector<std::uint64_t>{1, 2};
      hysteresis_bench::TableOptions table;
      for (int j = i + (has_seeds ? 2 : 1); j < argc; ++j) {
        const std::string option = argv[j];
        if (option == "--triangles-only") {
          table.sines = false;
        } else if (option == "--whole-command") {
          table.whole_command = true;
        } else if (option == "--rate" && j + 1 < argc) {
          table.rate = std::atof(argv[++j]);
        } else if (option == "--without" && j + 1 < argc &&
                   std::string("creep hysteresis mismatch noise").find(argv[j + 1]) != std::string::npos) {
          table.without.push_back(argv[++j]);
        } else {
          std::fprintf(stderr, "hysteresis_bench: unknown argument '%s' after %s\n", option.c_str(), arg.c_str());
          return 2;
        }
      }
      if (seeds.empty() || (arg == "--robustness" && !has_seeds)) {
        std::fprintf(stderr, "hysteresis_bench: %s needs seeds as FIRST-LAST or A,B,C\n", arg.c_str());
        return 2;
      }
      return arg == "--table" ? hysteresis_bench::compensationTable(seeds, table) : hysteresis_bench::robustness(seeds);
    }
    if (arg == "--quick") {
      g_frequency = 0.1;
    } else if (arg == "--axis" && i + 1 < argc && (std::string(argv[i + 1]) == "x" || std::string(argv[i + 1]) == "y")) {
      g_axis = std::string(argv[++i]) == "y" ? 1 : 0;
    } else if (arg == "--plays" && i + 1 < argc) {
      g_fit.plays = std::atoi(argv[++i]);
      if (g_fit.plays < 1 || g_fit.plays > PlaySum::kMaxPlays) {
        std::fprintf(stderr, "hysteresis_bench: --plays must be 1..%d\n", PlaySum::kMaxPlays);
        return 2;
      }
    } else if (arg == "--write-runs" && i + 1 < argc) {
      write_dir = argv[++i];
    } else {
      std::fprintf(stderr, "usage: hysteresis_bench [--quick] [--axis x|y] [--plays N] [--write-runs DIR] | --table "
                           "[SEEDS] [--triangles-only] [--rate F] [--without EFFECT] [--whole-command] | --robustness SEEDS\n");
      return 2;
    }
  }
  const char axis_name = "XY"[g_axis];
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("1. simulator defaults (every effect on), %c axis, %.3g Hz: BEFORE = open-loop triangle 0-10 V (2 periods, the\n"
              "   first a transient), FF / FF+H = the action's FEEDFORWARD triangle (32 um p-p) without / with the inverse;\n"
              "   loop width = max gap between ascending and descending branches / position range\n\n",
              axis_name, g_frequency);
  std::printf("seed | fit (through the plant): a0     RMS residual V (nm)  pred. | BEFORE   | FF       | FF+H     | "
              "FF+H static fit (a0)\n");
  HysteresisFit seed1;
  for (std::uint64_t seed : {1, 2, 3}) {
    const SimulatorConfig c = defaults(seed);
    RunRecord run;
    const double before = plainLoop(c, g_frequency, &run);
    const HysteresisFit fit = fitDynamic(run, c);
    const HysteresisFit fit_static = fitHysteresisRun(run, dcGain(c));
    if (seed == 1) seed1 = fit;
    if (seed == 1 && !write_dir.empty())
      writeRunFiles(run, write_dir + "/" + std::string(1, "xy"[g_axis]) + "_triangle_5V");
    const double ff = feedforwardLoop(c, std::nullopt, g_frequency), after = feedforwardLoop(c, fit.model, g_frequency),
                 after_static = feedforwardLoop(c, fit_static.model, g_frequency);
    std::printf("  %d  |                          %.4f  %.4g (%5.1f)  %6.3f %% | %6.3f %% | %6.3f %% | %6.3f %% | %6.3f %% (%.4f)\n",
                int(seed), fit.model.gain, fit.rms_residual, fit.rms_residual * dcGain(c) * 1e9,
                100 * fit.predicted_loop_width_after, 100 * before, 100 * ff, 100 * after, 100 * after_static,
                fit_static.model.gain);
    if (seed == 1) std::printf("     | solver: %s, KKT violation %.2g\n", fit.solver.c_str(), fit.kkt_violation);
  }
  const double t1 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("\n2. model mismatch: the seed-1 model on seeds 2-3\n\nseed | FF+H with the seed-1 model\n");
  for (std::uint64_t seed : {2, 3})
    std::printf("  %d  |     %6.3f %%\n", int(seed), 100 * feedforwardLoop(defaults(seed), seed1.model, g_frequency));
  const double t2 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("\n3. what is left (seed 1): the plain open-loop triangle (BEFORE) and the FF triangle on a stage without\n"
              "   hysteresis, and FF+H on a simulator with creep off (identified there)\n\n");
  SimulatorConfig no_h = defaults(1);
  no_h.hysteresis.enabled = false;
  const double creep_and_pole = plainLoop(no_h, g_frequency), ff_creep = feedforwardLoop(no_h, std::nullopt, g_frequency);
  no_h.creep.enabled = false;
  const double pole = plainLoop(no_h, g_frequency), ff_linear = feedforwardLoop(no_h, std::nullopt, g_frequency);
  SimulatorConfig no_creep = defaults(1);
  no_creep.creep.enabled = false;
  RunRecord run_nc;
  const double before_nc = plainLoop(no_creep, g_frequency, &run_nc);
  const HysteresisFit fit_nc = fitDynamic(run_nc, no_creep);
  const double after_nc = feedforwardLoop(no_creep, fit_nc.model, g_frequency);
  std::printf("no hysteresis, creep on:   BEFORE %6.3f %% (creep + 2 Hz pole + noise), FF %6.3f %% (creep + noise)\n",
              100 * creep_and_pole, 100 * ff_creep);
  std::printf("no hysteresis, creep off:  BEFORE %6.3f %% (2 Hz pole + noise),         FF %6.3f %% (noise, mismatch)\n",
              100 * pole, 100 * ff_linear);
  std::printf("creep off: BEFORE %6.3f %%, FF+H %6.3f %% (fit RMS residual %.3g V)\n", 100 * before_nc, 100 * after_nc,
              fit_nc.rms_residual);
  const double t3 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("\n4. tracking, seed 1 (the seed-1 model), %c axis, MTE / RMSTE nm\n\n"
              "experiment                          mode    | uncompensated    | compensated\n", axis_name);
  xystage_control::TrajectoryRequest tri;
  tri.type = static_cast<int>(xystage_control::Shape::kTriangle);
  tri.axes = g_axis == 0 ? xystage_control::kAxisMaskX : xystage_control::kAxisMaskY;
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

  std::printf("\n5. the identification's rate (seed 1): models fitted (through the plant) on 0.01 and 0.1 Hz triangles, the FF+H\n"
              "   loop width at both rates and the 10 Hz sine's FF tracking (MTE / RMSTE nm); creep is rate-dependent and the\n"
              "   model is not, so each model holds the creep of its own rate\n\n"
              "identified at | a0     | FF+H at 0.01 Hz | FF+H at 0.1 Hz | 10 Hz sine FF\n");
  for (const double f : {0.01, 0.1}) {
    RunRecord run;
    plainLoop(c1, f, &run);
    const HysteresisFit fit = fitDynamic(run, c1);
    xystage_control::TrajectoryRequest r = sine;
    r.mode = static_cast<int>(xystage_driver::ControllerMode::kFeedforward);
    const Tracking t = track(c1, fit.model, r);
    std::printf("   %4.2f Hz    | %.4f |     %6.3f %%    |    %6.3f %%    | %6.1f / %5.1f\n", f, fit.model.gain,
                100 * feedforwardLoop(c1, fit.model, 0.01), 100 * feedforwardLoop(c1, fit.model, 0.1), t.mte * 1e9,
                t.rms * 1e9);
  }
  const double t5 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\nwall time: part 1 %.1f s, part 2 %.1f s, part 3 %.1f s, part 4 %.1f s, part 5 %.1f s, total %.1f s\n", t1,
              t2 - t1, t3 - t2, t4 - t3, t5 - t4, t5);
  return 0;
}
