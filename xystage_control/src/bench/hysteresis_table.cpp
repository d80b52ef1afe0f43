// hysteresis_bench --table: tracking with and without hysteresis compensation over rates, modes and axes, each seed
// compensated with the model its own identification run gives (stage_identify --excitation triangle's defaults:
// a 0.1 Hz 0-10 V triangle per axis, fitted as xystage_identify_hysteresis fits it).
// Per move: MTE and RMSTE over the metric window (MoveResult) and the error more than kCornerGap from a turn of the
// reference (a triangle's corners, a sine's extremes, at 1/4 and 3/4 of each period): its max and RMS.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "hysteresis_bench_setup.h"

namespace hysteresis_bench {

namespace {

using xystage_control::Shape;
using xystage_control::TrajectoryRequest;
using xystage_driver::ControllerMode;

constexpr double kCornerGap = 0.010;  // s

struct Rate {
  double frequency;  // Hz
  int cycles, settling_cycles;
  double peak_to_peak, centre;  // m
};
// The slow rates at 24 um p-p about 17 um (the hysteresis steps' slow triangle), 2 and 5 Hz at 10 um p-p about 20.5 um
// (Eq. (42)'s triangle), 10 Hz at 5 um p-p (Table VI's sine; 10 um p-p at 10 Hz needs 11.7 V on X). 0.01 Hz: one
// measured cycle and no settling (100 s of loop time per move).
constexpr Rate kRates[] = {{0.01, 1, 0, 24e-6, 17e-6},  {0.05, 2, 1, 24e-6, 17e-6},  {0.1, 2, 1, 24e-6, 17e-6},
                           {0.5, 3, 1, 24e-6, 17e-6},   {1.0, 3, 1, 24e-6, 17e-6},   {2.0, 6, 2, 10e-6, 20.5e-6},
                           {5.0, 10, 5, 10e-6, 20.5e-6}, {10.0, 15, 10, 5e-6, 20.5e-6}};

struct Figures {
  bool ok = false;
  std::string why_not;
  double mte = 0, rmste = 0, away_max = 0, away_rms = 0;  // m
};

TrajectoryRequest request(int axis, Shape shape, const Rate& rate, ControllerMode mode) {
  TrajectoryRequest r;
  r.type = static_cast<int>(shape);
  r.mode = static_cast<int>(mode);
  r.axes = axis == 0 ? xystage_control::kAxisMaskX : xystage_control::kAxisMaskY;
  r.amplitude = rate.peak_to_peak / 2;
  r.offset = {rate.centre, rate.centre};
  r.frequency = rate.frequency;
  r.cycles = rate.cycles;
  r.settling_cycles = rate.settling_cycles;
  r.harmonics = shape == Shape::kTriangle ? 9 : 0;
  return r;
}

Figures play(const xystage_driver::SimulatorConfig& c, const Models& models, int axis, const TrajectoryRequest& r,
             xystage_control::HysteresisPath path) {
  xystage_control::TrajectorySettings settings;
  settings.max_duration = 400.0;  // s: the 0.01 Hz cycle and its approach
  settings.min_settling_time = 0.0;
  settings.default_settling_cycles = 0;  // the 0.01 Hz move: no settling cycle
  const auto o = compensatedSession(c, models, settings, path)->move(r, true);
  Figures f;
  if (!o.accepted) {
    f.why_not = o.why_not;
    return f;
  }
  f.ok = true;
  f.mte = o.result.max_tracking_error[axis];
  f.rmste = o.result.rms_tracking_error[axis];
  double sum = 0.0;
  std::size_t n = 0;
  const double period = 1.0 / r.frequency;
  const std::uint64_t proper_first = o.result.trajectory_first_index + o.move->approach_samples;
  for (const xystage_driver::Sample& s : o.samples) {
    if (s.index < o.result.window_first_index || s.index > o.result.window_last_index) continue;
    const double t = static_cast<double>(s.index - proper_first) * kTs;
    const double phase = t / period - std::floor(t / period);
    const double to_turn = std::min(std::abs(phase - 0.25), std::abs(phase - 0.75)) * period;
    const double e = s.reference[axis] - s.position[axis];
    if (to_turn <= kCornerGap) continue;
    f.away_max = std::max(f.away_max, std::abs(e));
    sum += e * e;
    ++n;
  }
  f.away_rms = n > 0 ? std::sqrt(sum / static_cast<double>(n)) : NAN;
  return f;
}

/// "off -> on" in nm, per seed, "; " between seeds.
std::string cell(const std::vector<std::pair<Figures, Figures>>& per_seed, double Figures::*field) {
  std::string out;
  char text[64];
  for (const auto& [off, on] : per_seed) {
    if (!out.empty()) out += "; ";
    if (!off.ok || !on.ok) {
      out += "refused";
      continue;
    }
    std::snprintf(text, sizeof(text), "%.1f → %.1f", off.*field * 1e9, on.*field * 1e9);
    out += text;
  }
  return out;
}

/// The seed's simulator with the effects named in `without` switched off (to find which effect a figure comes from).
xystage_driver::SimulatorConfig config(std::uint64_t seed, const TableOptions& options) {
  auto c = simulatorDefaults(seed);
  for (const std::string& effect : options.without) {
    if (effect == "creep") c.creep.enabled = false;
    if (effect == "hysteresis") c.hysteresis.enabled = false;
    if (effect == "mismatch") c.mismatch.enabled = false;
    if (effect == "noise") c.noise.enabled = false;
  }
  return c;
}

}  // namespace

int compensationTable(const std::vector<std::uint64_t>& seeds, const TableOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("compensation table: simulator defaults (every effect on), seeds");
  for (std::uint64_t s : seeds) std::printf(" %llu", static_cast<unsigned long long>(s));
  std::printf(";\neach seed compensated with the model of its own identification run (0.1 Hz 0-10 V triangle per axis,\n"
              "fitted through the nominal plant, 20 plays). Moves: < 2 Hz 24 um p-p about 17 um, >= 2 Hz 10 um p-p about\n"
              "20.5 um; triangles with 9 harmonics. Cells: uncompensated -> compensated, nm, one per seed (';').\n"
              "away = more than %.0f ms from a turn (corner / extreme) of the reference.\n\n", kCornerGap * 1e3);
  std::vector<Models> models;
  for (std::uint64_t seed : seeds) {
    const auto fits = identifyBothAxes(config(seed, options));
    models.push_back(modelsOf(fits));
    for (int a = 0; a < 2; ++a) {
      if (!fits.fits[a]) {
        std::printf("seed %llu %c: fit FAILED: %s\n", static_cast<unsigned long long>(seed), "XY"[a],
                    fits.failures[a].c_str());
        continue;
      }
      std::printf("seed %llu %c: a0 %.4f, predicted loop width after %.3f %%, %s\n",
                  static_cast<unsigned long long>(seed), "XY"[a], fits.fits[a]->model.gain,
                  100 * fits.fits[a]->predicted_loop_width_after, fits.fits[a]->solver.c_str());
    }
  }
  const double t_ident = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\n| axis | shape | rate Hz | p-p um | mode | MTE nm | RMSTE nm | away max nm | away RMS nm |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  const auto path = options.whole_command ? xystage_control::HysteresisPath::kWholeCommand
                                          : xystage_control::HysteresisPath::kFeedforward;
  std::printf("the inverse on %s\n", options.whole_command ? "the whole command, feedforward + feedback (--whole-command)"
                                                            : "the feedforward (the PID's output added after it)");
  std::vector<Shape> shapes{Shape::kTriangle};
  if (options.sines) shapes.push_back(Shape::kSine);
  for (const Shape shape : shapes) {
    for (int axis = 0; axis < 2; ++axis) {
      for (const Rate& rate : kRates) {
        for (const ControllerMode mode : {ControllerMode::kFeedforward, ControllerMode::kFeedforwardFeedback}) {
          const TrajectoryRequest r = request(axis, shape, rate, mode);
          if (options.rate > 0.0 && options.rate != rate.frequency) continue;
          std::vector<std::pair<Figures, Figures>> per_seed;
          std::string refusal;
          for (std::size_t i = 0; i < seeds.size(); ++i) {
            const auto c = config(seeds[i], options);
            per_seed.emplace_back(play(c, Models{}, axis, r, path), play(c, models[i], axis, r, path));
            for (const Figures* f : {&per_seed.back().first, &per_seed.back().second})
              if (!f->ok && refusal.empty()) refusal = f->why_not;
          }
          std::printf("| %c | %s | %g | %g | %s | %s | %s | %s | %s |\n", "XY"[axis],
                      shape == Shape::kTriangle ? "triangle" : "sine", rate.frequency, r.amplitude * 2e6,
                      mode == ControllerMode::kFeedforward ? "FF" : "FF+FB", cell(per_seed, &Figures::mte).c_str(),
                      cell(per_seed, &Figures::rmste).c_str(), cell(per_seed, &Figures::away_max).c_str(),
                      cell(per_seed, &Figures::away_rms).c_str());
          if (!refusal.empty()) std::printf("  (refused: %s)\n", refusal.c_str());
          std::fflush(stdout);
        }
      }
    }
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\nwall time: identification %.1f s, moves %.1f s, total %.1f s\n", t_ident, total - t_ident, total);
  return 0;
}

}  // namespace hysteresis_bench
