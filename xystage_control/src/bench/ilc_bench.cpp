// ilc_bench: iterative learning control on the ROS-free simulator, every effect on (mismatch,
// cross-coupling, hysteresis, creep, 1 nm RMS noise, quantisation, saturation), against the acceptance bars:
//   1. per pass MTE / RMSTE of the Table VI 10 Hz 5 um p-p FF+FB sine (config/experiments.yaml), the 5 Hz 10 um p-p
//      and 50 Hz 1 um p-p FF+FB triangles, and the 10 um circles at 1 and 2 Hz (contour RMS, Y's MTE over X's),
//      seeds 1-3, default LearningOptions;
//   2. 100 passes of one case (the 10 Hz sine, seed 1, no stop rule): the correction and the error every 10 passes;
//   3. the correction learned on seed 1 saved and loaded through LearnedStore (a temporary directory) and
//      continued on seeds 2 and 3 (another mismatch).
// Usage: ilc_bench [--case sine|tri5|tri50|circle1|circle2|all] [--seeds N] [--skip-long]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "xystage_control/learning/learning.h"
#include "xystage_control/testing/paper_experiments.h"
#include "xystage_control/testing/simulated_session.h"

using namespace xystage_control;
using learning::LearningOptions;
using xystage_driver::SimulatorConfig;

namespace {

constexpr double kNm = 1e9;

struct Case {
  std::string name, title;
  TrajectoryRequest request;
  int passes = 20;
  bool circle = false;
  double range = 0.0;  // m, p-p (triangles: the bar is RMSTE / range)
};

std::vector<Case> cases(const ExperimentTable& table) {
  std::vector<Case> c;
  Case sine{"sine", "10 Hz 5 um p-p sine FF+FB (table6_sine_10hz_ffb); bar MTE < 8 nm, RMSTE < 2.5 nm in 15 passes",
            table.at("table6_sine_10hz_ffb").request, 15};
  c.push_back(sine);
  Case tri5{"tri5", "5 Hz 10 um p-p triangle FF+FB (eq42_triangle_5hz_ffb, amplitude 5 um); bar RMSTE < 0.1 % = 10 nm",
            table.at("eq42_triangle_5hz_ffb").request, 20};
  tri5.request.amplitude = 5e-6;
  tri5.range = 10e-6;
  c.push_back(tri5);
  Case tri50{"tri50", "50 Hz 1 um p-p triangle FF+FB (amplitude 0.5 um, 30 cycles, 20 settling); bar RMSTE < 1 % = 10 nm",
             table.at("eq42_triangle_5hz_ffb").request, 20};
  tri50.request.amplitude = 0.5e-6;
  tri50.request.frequency = 50.0;
  tri50.request.cycles = 30;
  tri50.request.settling_cycles = 20;
  tri50.range = 1e-6;
  c.push_back(tri50);
  Case c1{"circle1", "10 um circle at 1 Hz FF+FB (fig26_circle_62um_s); bar contour RMS < 2.5 nm, Y MTE <= 1.3 X MTE",
          table.at("fig26_circle_62um_s").request, 20, true};
  c.push_back(c1);
  Case c2{"circle2", "10 um circle at 2 Hz FF+FB (fig26_circle_126um_s); bar contour RMS < 2.5 nm, Y MTE <= 1.3 X MTE",
          table.at("fig26_circle_126um_s").request, 20, true};
  c.push_back(c2);
  return c;
}

void printPass(const SimulatedSession::Learning& l, std::size_t i) {
  const learning::PassRecord& p = l.history[i];
  const MoveResult& r = l.results[i];
  std::printf("  %3d  %5.3f  %8.2f %8.2f  %7.2f %7.2f  %8.2f  %7.4f  %6zu  %s\n", p.pass, p.learning_gain,
              r.max_tracking_error[0] * kNm, r.max_tracking_error[1] * kNm, r.rms_tracking_error[0] * kNm,
              r.rms_tracking_error[1] * kNm, r.rms_contour_error * kNm, l.correction_rms[i], l.clipped[i],
              p.rolled_back ? "rolled back" : "");
}

const char* kHeader =
    "  pass alpha   MTE X/Y nm          RMSTE X/Y nm     contour   corr V  clipped\n";

struct Best {
  double mte[2], rms[2], contour;
  int pass;
};

Best best(const SimulatedSession::Learning& l) {
  Best b{};
  double t = HUGE_VAL;
  for (std::size_t i = 0; i < l.history.size(); ++i) {
    if (l.history[i].rolled_back) continue;
    const double v = std::hypot(l.history[i].rms_error[0], l.history[i].rms_error[1]);
    if (v < t) {
      t = v;
      const MoveResult& r = l.results[i];
      b = Best{{r.max_tracking_error[0], r.max_tracking_error[1]},
               {r.rms_tracking_error[0], r.rms_tracking_error[1]},
               r.rms_contour_error,
               l.history[i].pass};
    }
  }
  return b;
}

std::string verdict(const Case& c, const Best& b) {
  char text[200];
  bool ok;
  if (c.circle) {
    ok = b.contour < 2.5e-9 && b.mte[1] <= 1.3 * b.mte[0];
    std::snprintf(text, sizeof text, "contour RMS %.2f nm, Y/X MTE %.2f (%.2f / %.2f nm), Y/X RMSTE %.2f",
                  b.contour * kNm, b.mte[1] / b.mte[0], b.mte[1] * kNm, b.mte[0] * kNm, b.rms[1] / b.rms[0]);
  } else if (c.range > 0.0) {
    ok = b.rms[0] < (c.name == "tri5" ? 0.001 : 0.01) * c.range;
    std::snprintf(text, sizeof text, "RMSTE %.2f nm = %.3f %% of the range", b.rms[0] * kNm, 100 * b.rms[0] / c.range);
  } else {
    ok = b.mte[0] < 8e-9 && b.rms[0] < 2.5e-9;
    std::snprintf(text, sizeof text, "MTE %.2f nm, RMSTE %.2f nm", b.mte[0] * kNm, b.rms[0] * kNm);
  }
  return std::string(ok ? "MET" : "MISSED") + " (best pass " + std::to_string(b.pass) + ": " + text + ")";
}

}  // namespace

int main(int argc, char** argv) {
  std::string only = "all";
  int seeds = 3;
  bool skip_long = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--case") == 0 && i + 1 < argc) {
      only = argv[++i];
    } else if (std::strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
      seeds = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--skip-long") == 0) {
      skip_long = true;
    } else {
      std::fprintf(stderr, "usage: ilc_bench [--case sine|tri5|tri50|circle1|circle2|all] [--seeds N] [--skip-long]\n");
      return 2;
    }
  }
  const auto wall_start = std::chrono::steady_clock::now();
  const ExperimentTable table = ExperimentTable::load(defaultExperimentsFile());
  const TrajectorySettings settings;
  const LearningOptions options;
  std::printf("ilc_bench: simulator defaults (every effect on), seeds 1-%d; LearningOptions: learning_gain %.2f, "
              "q_bandwidth %.0f Hz, model_uncertainty %.2f, stop_improvement %.2f, patience %d, rollback_growth %.2f, "
              "max_correction %.1f V\n",
              seeds, options.learning_gain, options.q_bandwidth, options.model_uncertainty, options.stop_improvement,
              options.patience, options.rollback_growth, options.max_correction);
  std::printf("metrics after the settling cycles, as the action reports them; pass 1 is FF+FB without correction\n");
  std::vector<std::string> summary;
  for (const Case& c : cases(table)) {
    if (only != "all" && only != c.name) continue;
    std::printf("\n== %s ==\n", c.title.c_str());
    for (int seed = 1; seed <= seeds; ++seed) {
      SimulatorConfig sim;
      sim.seed = seed;
      const PidParameterSet gains = defaultGainSet(sim.nominal, sim.sample_period);
      SimulatedSession session(sim, gains, settings);
      const auto t0 = std::chrono::steady_clock::now();
      const SimulatedSession::Learning l = session.learn(c.request, options, c.passes);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("seed %d, key %s:\n%s", seed, l.key.c_str(), kHeader);
      for (std::size_t i = 0; i < l.history.size(); ++i) printPass(l, i);
      if (c.circle) {
        // Why Y's MTE: one more pass with the best correction, its error split into the part repeated every
        // period (mean over the measured periods at the same phase) and the rest (noise, creep).
        const SimulatedSession::Outcome o = session.moveWithCorrection(c.request, l.correction);
        const auto e = SimulatedSession::properError(o);
        const std::size_t n = o.move->properSamples(), w0 = o.move->settling_samples;
        const std::size_t period = static_cast<std::size_t>(std::llround(1.0 / (o.move->frequency * sim.sample_period)));
        const std::size_t periods = (n - w0) / period;
        std::printf("  diagnosis (one more pass with the best correction, %zu periods): ", periods);
        for (int a = 0; a < 2; ++a) {
          std::vector<double> mean(period, 0.0);
          for (std::size_t p = 0; p < periods; ++p)
            for (std::size_t k = 0; k < period; ++k) mean[k] += e[a][w0 + p * period + k] / periods;
          double rep = 0.0, rest = 0.0, total = 0.0;
          for (std::size_t p = 0; p < periods; ++p)
            for (std::size_t k = 0; k < period; ++k) {
              const double v = e[a][w0 + p * period + k];
              rep = std::max(rep, std::abs(mean[k]));
              rest = std::max(rest, std::abs(v - mean[k]));
              total = std::max(total, std::abs(v));
            }
          std::printf("%s max |e| %.2f nm = repeated part max %.2f nm + rest max %.2f nm%s", a == 0 ? "X" : "Y",
                      total * kNm, rep * kNm, rest * kNm, a == 0 ? "; " : "\n");
        }
      }
      if (c.circle) {
        // Pass to pass: two more passes with the same (best) correction. Their mean is the repeatable error plus
        // noise / sqrt 2; their half-difference is what does not repeat from pass to pass (what learning cannot
        // remove), also divided by sqrt 2 to be on the scale of one pass.
        const SimulatedSession::Outcome o1 = session.moveWithCorrection(c.request, l.correction);
        const SimulatedSession::Outcome o2 = session.moveWithCorrection(c.request, l.correction);
        const auto e1 = SimulatedSession::properError(o1), e2 = SimulatedSession::properError(o2);
        const std::size_t w0 = o1.move->settling_samples, n = o1.move->properSamples();
        std::printf("  pass to pass (two more passes with the same correction; the mean of the two is what repeats, their\n"
                    "  half-difference x sqrt 2 what does not, on the scale of one pass):\n");
        for (int a = 0; a < 2; ++a) {
          double mmax = 0, mrms = 0, dmax = 0, drms = 0, t1 = 0, t2 = 0;
          std::size_t kmax = 0;
          for (std::size_t k = w0; k < n; ++k) {
            const double m = 0.5 * (e1[a][k] + e2[a][k]), d = (e2[a][k] - e1[a][k]) / std::sqrt(2.0);
            if (std::abs(m) > mmax) kmax = k;
            mmax = std::max(mmax, std::abs(m));
            dmax = std::max(dmax, std::abs(d));
            mrms += m * m;
            drms += d * d;
            t1 = std::max(t1, std::abs(e1[a][k]));
            t2 = std::max(t2, std::abs(e2[a][k]));
          }
          const double cnt = double(n - w0);
          std::printf("    %s: MTE %.2f / %.2f nm; repeating max %.2f rms %.2f nm (max at sample %zu of %zu..%zu); "
                      "not repeating max %.2f rms %.2f nm\n", a == 0 ? "X" : "Y", t1 * kNm, t2 * kNm, mmax * kNm,
                      std::sqrt(mrms / cnt) * kNm, kmax, w0, n, dmax * kNm, std::sqrt(drms / cnt) * kNm);
        }
      }
      const std::string v = verdict(c, best(l));
      std::printf("  -> %s; %s; %.1f s wall\n", l.status.c_str(), v.c_str(), wall);
      summary.push_back(c.name + " seed " + std::to_string(seed) + ": " + v);
    }
  }
  if (!skip_long && (only == "all" || only == "sine")) {
    std::printf("\n== 100 passes of the 10 Hz sine, seed 1, no stop rule (patience 1000, no rollback limit): bounded? ==\n");
    SimulatorConfig sim;
    sim.seed = 1;
    SimulatedSession session(sim, defaultGainSet(sim.nominal, sim.sample_period), settings);
    LearningOptions o = options;
    o.patience = 1000;
    const SimulatedSession::Learning l = session.learn(table.at("table6_sine_10hz_ffb").request, o, 100);
    std::printf("  pass  alpha  RMS correction V  RMSTE X nm  MTE X nm\n");
    for (std::size_t i = 0; i < l.history.size(); ++i) {
      if ((i + 1) % 10 != 0 && i != 0) continue;
      std::printf("  %4d  %5.3f  %16.5f  %10.3f  %8.3f %s\n", l.history[i].pass, l.history[i].learning_gain,
                  l.correction_rms[i], l.results[i].rms_tracking_error[0] * kNm,
                  l.results[i].max_tracking_error[0] * kNm, l.history[i].rolled_back ? "rolled back" : "");
    }
    std::printf("  -> %s\n", l.status.c_str());

    std::printf("\n== learned on seed 1 (15 passes), saved and loaded through LearnedStore, continued on seeds 2, 3 ==\n");
    const std::string dir = (std::filesystem::temp_directory_path() / "ilc_bench_store").string();
    std::filesystem::remove_all(dir);
    const learning::LearnedStore store(dir);
    SimulatorConfig s1;
    s1.seed = 1;
    SimulatedSession teach(s1, defaultGainSet(s1.nominal, s1.sample_period), settings);
    const SimulatedSession::Learning taught = teach.learn(table.at("table6_sine_10hz_ffb").request, options, 15);
    learning::LearnedCorrection saved;
    saved.key = taught.key;
    saved.sample_period = s1.sample_period;
    saved.correction = taught.correction;
    saved.history = taught.history;
    saved.description = taught.move->description;
    std::string why;
    if (!store.save(saved, &why)) std::printf("  save failed: %s\n", why.c_str());
    for (int seed = 2; seed <= 3; ++seed) {
      SimulatorConfig sim2;
      sim2.seed = seed;
      SimulatedSession session2(sim2, defaultGainSet(sim2.nominal, sim2.sample_period), settings);
      const std::size_t n = taught.move->properSamples();
      const auto loaded = store.load(taught.key, sim2.sample_period, n, &why);
      if (!loaded) {
        std::printf("  seed %d: load refused: %s\n", seed, why.c_str());
        continue;
      }
      const SimulatedSession::Learning l2 =
          session2.learn(table.at("table6_sine_10hz_ffb").request, options, 15, &loaded->correction);
      std::printf("seed %d, loaded %s (learned on seed 1, best pass %d):\n%s", seed, loaded->key.c_str(),
                  best(taught).pass, kHeader);
      for (std::size_t i = 0; i < l2.history.size(); ++i) printPass(l2, i);
      std::printf("  -> %s; %s\n", l2.status.c_str(), verdict(cases(table)[0], best(l2)).c_str());
      summary.push_back("sine loaded on seed " + std::to_string(seed) + ": " + verdict(cases(table)[0], best(l2)));
    }
    std::filesystem::remove_all(dir);
  }
  std::printf("\n== summary ==\n");
  for (const std::string& s : summary) std::printf("%s\n", s.c_str());
  std::printf("wall time %.1f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count());
  return 0;
}
