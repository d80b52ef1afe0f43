// hysteresis_bench --robustness SEEDS: what `stage_identify --excitation triangle` does, on every seed: a 0.1 Hz
// 0-10 V triangle per axis, fitted as xystage_identify_hysteresis fits it; then the bar, per axis: the compensated
// open-loop FEEDFORWARD triangle at 0.05 Hz, 24 um p-p about 17 um (1 settling + 1 measured cycle), leaves a loop
// narrower than 1 % of the range. Exit 0 when every axis of every seed is fitted and meets the bar.
#include <chrono>
#include <cstdio>

#include "hysteresis_bench_setup.h"

namespace hysteresis_bench {

namespace {

constexpr double kBar = 0.01;  // loop width / range

/// Loop width (position against reference over the metric window) of the slow FEEDFORWARD triangle on `axis`;
/// -1 when refused.
double slowTriangleLoop(const xystage_driver::SimulatorConfig& c, const Models& models, int axis) {
  xystage_control::TrajectoryRequest r;
  r.type = static_cast<int>(xystage_control::Shape::kTriangle);
  r.mode = static_cast<int>(xystage_driver::ControllerMode::kFeedforward);
  r.axes = axis == 0 ? xystage_control::kAxisMaskX : xystage_control::kAxisMaskY;
  r.offset = {17e-6, 17e-6};
  r.amplitude = 12e-6;
  r.frequency = 0.05;
  r.cycles = 2;
  r.settling_cycles = 1;
  r.harmonics = 9;
  xystage_control::TrajectorySettings settings;
  settings.max_duration = 60.0;
  const auto o = compensatedSession(c, models, settings)->move(r, true);
  if (!o.accepted) {
    std::printf("  (refused: %s)\n", o.why_not.c_str());
    return -1.0;
  }
  std::vector<double> ref, pos;
  for (const xystage_driver::Sample& s : o.samples) {
    if (s.index < o.result.window_first_index || s.index > o.result.window_last_index) continue;
    ref.push_back(s.reference[axis]);
    pos.push_back(s.position[axis]);
  }
  return xystage_control::hysteresis::loopWidth(ref, pos);
}

}  // namespace

int robustness(const std::vector<std::uint64_t>& seeds) {
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("robustness: stage_identify --excitation triangle replayed (0.1 Hz 0-10 V triangle per axis, 20 plays), then\n"
              "the compensated 0.05 Hz 24 um p-p FF triangle's loop width (bar < %.0f %%); every effect on\n\n"
              "| seed | axis | a0 | fit's predicted loop | compensated loop | solver | verdict |\n|---|---|---|---|---|---|---|\n",
              100 * kBar);
  int failed = 0;
  for (std::uint64_t seed : seeds) {
    const auto c = simulatorDefaults(seed);
    const auto fits = identifyBothAxes(c);
    const Models models = modelsOf(fits);
    for (int a = 0; a < 2; ++a) {
      if (!fits.fits[a]) {
        std::printf("| %llu | %c | - | - | - | FAILED: %s | FAIL |\n", static_cast<unsigned long long>(seed), "XY"[a],
                    fits.failures[a].c_str());
        ++failed;
        continue;
      }
      Models one;
      one[a] = models[a];
      const double width = slowTriangleLoop(c, one, a);
      const bool pass = width >= 0.0 && width < kBar;
      failed += pass ? 0 : 1;
      std::printf("| %llu | %c | %.4f | %.3f %% | %.3f %% | %s | %s |\n", static_cast<unsigned long long>(seed), "XY"[a],
                  fits.fits[a]->model.gain, 100 * fits.fits[a]->predicted_loop_width_after, 100 * width,
                  fits.fits[a]->solver.c_str(), pass ? "pass" : "FAIL");
      std::fflush(stdout);
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\n%zu seeds, %d axis fit(s) failed or missed the bar; wall time %.1f s\n", seeds.size(), failed, wall);
  return failed == 0 ? 0 : 1;
}

}  // namespace hysteresis_bench
