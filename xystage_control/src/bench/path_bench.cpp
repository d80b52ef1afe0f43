// path_bench: the PATH and RASTER shapes on the simulator, ROS-free, like control_bench (manual pacing,
// fixed seed). Not run by ctest. Sections:
//  1. effects off, FF only: a PATH of 20 kHz samples of the Table VI 10 Hz sine against the SINE goal;
//  2. effects off, FF only: a seeded smooth random path band-limited to 50 Hz whose input spans 80 % of 0-10 V;
//  3. every effect on, FF+FB: PATH and SINE on the same sine;
//  4. every effect on, FF+FB: rasters (20x20 um Y fast 10 Hz, 10x10 um X fast 5 Hz) and trace RMS against line rate,
//     up to the fastest rate the validation accepts (found by bisection on TrajectoryBuilder::build); --sweep-csv
//     writes that sweep (SI units) for scripts/plot_line_rate (xystage_bringup).
//
//   path_bench [--seed N] [--lines N] [--sweep-lines N] [--sweep-csv FILE]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "xystage_control/testing/paper_experiments.h"
#include "xystage_control/control/path_inversion.h"
#include "xystage_control/testing/simulated_session.h"
#include "xystage_control/trajectory/raster_trajectory.h"

using namespace xystage_control;
using xystage_driver::SimulatorConfig;

namespace {

constexpr double kNm = 1e9, kUm = 1e6;

/// The PATH request of the 20 kHz samples of a SINE request's reference (the same axes, mode and window start),
/// `extra` periods longer: 0.25 ends the path on a crest (zero velocity into the post-view rest).
TrajectoryRequest sineAsPath(const TrajectoryBuilder& b, TrajectoryRequest sine, std::int64_t settling_cycles,
                             double extra = 0.25) {
  std::string why;
  const std::size_t samples = static_cast<std::size_t>(std::llround((sine.cycles + extra) / sine.frequency / 5e-5));
  sine.cycles += 1;
  auto t = b.build(sine, sine.offset, &why);
  for (auto& ref : t->reference) {
    if (!ref.empty()) ref.resize(samples);
  }
  TrajectoryRequest p;
  p.type = static_cast<int>(Shape::kPath);
  p.axes = sine.axes;
  p.mode = sine.mode;
  if (sine.axes & kAxisMaskX) p.path_x = t->reference[0];
  if (sine.axes & kAxisMaskY) p.path_y = t->reference[1];
  p.path_settling_time = settling_cycles / sine.frequency;
  return p;
}

void printResult(const char* label, const SimulatedSession::Outcome& o) {
  if (!o.accepted) {
    std::printf("%-44s refused: %s\n", label, o.why_not.c_str());
    return;
  }
  std::printf("%-44s MTE x %8.3f nm  RMSTE x %8.3f nm | MTE y %8.3f nm  RMSTE y %8.3f nm  (%.2f-%.2f s)\n", label,
              o.result.max_tracking_error[0] * kNm, o.result.rms_tracking_error[0] * kNm,
              o.result.max_tracking_error[1] * kNm, o.result.rms_tracking_error[1] * kNm, o.result.window_start,
              o.result.window_end);
}

TrajectoryRequest raster(int fast, double rate, double size, std::int64_t lines, int slow_mode = 0) {
  // centred in the reachable range
  return rasterRequest(fast, rate, lines, {18.5e-6 - size / 2, 18.3e-6 - size / 2}, {size, size}, slow_mode);
}

/// Worst trace-line RMS and max error and slow-axis straightness over the lines of a raster result.
void printRaster(const char* label, double size, const SimulatedSession::Outcome& o) {
  if (!o.accepted) {
    std::printf("%-34s refused: %s\n", label, o.why_not.c_str());
    return;
  }
  const MoveResult& m = o.result;
  const double worst_rms = *std::max_element(m.line_rms_error.begin(), m.line_rms_error.end());
  const double worst_max = *std::max_element(m.line_max_error.begin(), m.line_max_error.end());
  const double worst_straight = *std::max_element(m.line_straightness.begin(), m.line_straightness.end());
  double mean_rms = 0.0;
  for (double v : m.line_rms_error) mean_rms += v / m.line_rms_error.size();
  std::printf("%-34s %3zu lines: trace RMS mean %7.2f nm, worst %7.2f nm (%.4f %% of the line), max %7.2f nm, "
              "slow-axis straightness worst %6.2f nm\n",
              label, m.line_rms_error.size(), mean_rms * kNm, worst_rms * kNm, 100 * worst_rms / size, worst_max * kNm,
              worst_straight * kNm);
}

/// Worst trace-line RMS (m) of an accepted raster.
double worstRms(const MoveResult& m) { return *std::max_element(m.line_rms_error.begin(), m.line_rms_error.end()); }

/// The fastest line rate in [ok, bad) the validation accepts for this raster (`ok` accepted, `bad` refused), to 0.1 %,
/// and the refusal just above it.
double fastestAccepted(const TrajectoryBuilder& b, const AxisArray& from, TrajectoryRequest r, double ok, double bad,
                       std::string* why_above) {
  while (bad / ok > 1.001) {
    const double mid = std::sqrt(ok * bad);
    r.raster_line_rate = mid;
    std::string why;
    if (b.build(r, from, &why)) {
      ok = mid;
    } else {
      bad = mid;
      *why_above = why;
    }
  }
  return ok;
}

/// One row of the line-rate sweep CSV: `kind` run (a raster played) or limit (the fastest accepted rate).
void csvRow(std::ofstream& csv, const char* kind, int fast, double size, double rate, std::int64_t lines,
            const SimulatedSession::Outcome* o, const std::string& reason) {
  csv << kind << ',' << (fast == 0 ? "x" : "y") << ',' << size << ',' << rate << ',' << lines << ',';
  if (o != nullptr && o->accepted) {
    const MoveResult& m = o->result;
    double mean_rms = 0.0;
    for (double v : m.line_rms_error) mean_rms += v / m.line_rms_error.size();
    csv << 1 << ',' << mean_rms << ',' << worstRms(m) << ','
        << *std::max_element(m.line_max_error.begin(), m.line_max_error.end()) << ','
        << *std::max_element(m.line_straightness.begin(), m.line_straightness.end()) << ",\n";
    return;
  }
  std::string quoted = reason;
  for (std::size_t i = 0; (i = quoted.find('"', i)) != std::string::npos; i += 2) quoted.insert(i, 1, '"');
  csv << (o != nullptr ? "0" : "") << ",,,,,\"" << quoted << "\"\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1;
  std::int64_t lines = 100, sweep_lines = 10;
  std::string sweep_csv;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--seed") == 0 && has_value)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else if (std::strcmp(argv[i], "--lines") == 0 && has_value)
      lines = std::atoll(argv[++i]);
    else if (std::strcmp(argv[i], "--sweep-lines") == 0 && has_value)
      sweep_lines = std::atoll(argv[++i]);
    else if (std::strcmp(argv[i], "--sweep-csv") == 0 && has_value)
      sweep_csv = argv[++i];
    else {
      std::fprintf(stderr, "usage: path_bench [--seed N] [--lines N] [--sweep-lines N] [--sweep-csv FILE]\n");
      return 2;
    }
  }
  SimulatorConfig sim;
  sim.seed = seed;
  const double ts = sim.sample_period;
  const PidParameterSet gains = defaultGainSet(sim.nominal, ts);
  const TrajectorySettings settings;
  const TrajectoryBuilder builder(settings, {InverseModel(sim.nominal[0], ts), InverseModel(sim.nominal[1], ts)});
  const ExperimentTable table = ExperimentTable::load(defaultExperimentsFile());
  std::printf("path_bench: simulator seed %llu; Ts = %.0f us; PATH/RASTER preview %.0f ms, post-view %.0f ms\n\n",
              static_cast<unsigned long long>(seed), ts * 1e6, settings.path_preview * 1e3,
              settings.path_postview * 1e3);

  TrajectoryRequest sine = table.at("table6_sine_10hz_fb").request;
  const std::int64_t settling = sine.settling_cycles > 0 ? sine.settling_cycles : 10;
  sine.settling_cycles = settling;
  std::printf("== 1. Effects off, FEEDFORWARD only: 10 Hz 5 um p-p sine on X, SINE goal vs PATH of its 20 kHz samples ==\n");
  for (bool quantised : {false, true}) {
    SimulatorConfig ideal = SimulatorConfig::ideal();
    ideal.seed = seed;
    ideal.quantisation.enabled = quantised;
    TrajectoryRequest s = sine;
    s.mode = static_cast<int>(ControllerMode::kFeedforward);
    {
      SimulatedSession session(ideal, gains, settings);
      printResult(quantised ? "SINE, 16-bit DAC/ADC" : "SINE, no quantisation", session.move(s));
    }
    {
      SimulatedSession session(ideal, gains, settings);
      printResult(quantised ? "PATH (15.25 periods), 16-bit DAC/ADC" : "PATH (15.25 periods), no quantisation",
                  session.move(sineAsPath(builder, s, settling)));
    }
    {
      SimulatedSession session(ideal, gains, settings);
      printResult(quantised ? "PATH (15 periods), 16-bit DAC/ADC" : "PATH (15 periods), no quantisation",
                  session.move(sineAsPath(builder, s, settling, 0.0)));
    }
  }

  std::printf("\n== 2. Effects off, FEEDFORWARD only: random path band-limited to 50 Hz (seed %llu), input spanning "
              "80 %% of 0-10 V on each axis ==\n",
              static_cast<unsigned long long>(seed));
  {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    const std::size_t n = static_cast<std::size_t>(2.0 / ts);  // 2 s of motion after 1 s of rest
    const std::size_t rest = static_cast<std::size_t>(1.0 / ts);
    TrajectoryRequest p;
    p.type = static_cast<int>(Shape::kPath);
    p.axes = kAxisMaskX | kAxisMaskY;
    p.mode = static_cast<int>(ControllerMode::kFeedforward);
    p.path_settling_time = 1.0;  // the rest: the FF-only approach's lag through Gxx's 2 Hz pole decays (13 tau)
    for (int a = 0; a < 2; ++a) {
      // Sum of 20 sines at 0.5-50 Hz with random phases and 1/f amplitudes, under a sin^2 window (starts and ends at
      // rest), then scaled and centred so that its inverse spans 1..9 V.
      std::vector<double> q(n, 0.0);
      for (int i = 0; i < 20; ++i) {
        const double f = 0.5 + 49.5 * uniform(rng), phase = 2 * M_PI * uniform(rng);
        for (std::size_t k = 0; k < n; ++k) q[k] += std::sin(2 * M_PI * f * k * ts + phase) / f;
      }
      for (std::size_t k = 0; k < n; ++k) q[k] *= std::pow(std::sin(M_PI * k / (n - 1)), 2);
      std::vector<double> padded(q);
      padded.insert(padded.begin(), static_cast<std::size_t>(settings.path_preview / ts), 0.0);
      padded.insert(padded.end(), static_cast<std::size_t>(settings.path_postview / ts), 0.0);
      const std::vector<double> w = invertPath(builder.inverse(a), padded, ts);
      const auto [lo, hi] = std::minmax_element(w.begin(), w.end());
      const double scale = 8.0 / (*hi - *lo);  // m per unit of q: the input spans 8 V
      const double centre_v = 5.0 - scale * (*hi + *lo) / 2.0;
      const double centre = centre_v * builder.inverse(a).dcGain();
      std::vector<double>& path = a == 0 ? p.path_x : p.path_y;
      path.assign(rest + n, centre);
      for (std::size_t k = 0; k < n; ++k) path[rest + k] = centre + scale * q[k];
      const auto [plo, phi] = std::minmax_element(path.begin(), path.end());
      std::printf("%s: path %.3f .. %.3f um, input %.3f .. %.3f V\n", a == 0 ? "x" : "y", *plo * kUm, *phi * kUm,
                  centre_v + scale * *lo, centre_v + scale * *hi);
    }
    for (bool quantised : {false, true}) {
      SimulatorConfig ideal = SimulatorConfig::ideal();
      ideal.seed = seed;
      ideal.quantisation.enabled = quantised;
      SimulatedSession session(ideal, gains, settings);
      printResult(quantised ? "random PATH, 16-bit DAC/ADC" : "random PATH, no quantisation", session.move(p));
    }
  }

  std::printf("\n== 3. Every effect on (seed %llu), FF+FB: the Table VI 10 Hz sine as SINE and as PATH (15.25 periods) "
              "==\n",
              static_cast<unsigned long long>(seed));
  {
    TrajectoryRequest s = table.at("table6_sine_10hz_ffb").request;
    s.settling_cycles = settling;
    MoveResult rs, rp;
    {
      SimulatedSession session(sim, gains, settings);
      const auto o = session.move(s);
      printResult("SINE", o);
      rs = o.result;
    }
    {
      SimulatedSession session(sim, gains, settings);
      const auto o = session.move(sineAsPath(builder, s, settling));
      printResult("PATH", o);
      rp = o.result;
    }
    std::printf("PATH / SINE: MTE %.3f, RMSTE %.3f\n", rp.max_tracking_error[0] / rs.max_tracking_error[0],
                rp.rms_tracking_error[0] / rs.rms_tracking_error[0]);
  }

  std::printf("\n== 4. Every effect on (seed %llu), FF+FB: rasters, staircase slow axis, turnarounds rounded over 10 %% "
              "of a trace; per-line metrics over the central 80 %% of each trace ==\n",
              static_cast<unsigned long long>(seed));
  {
    SimulatedSession session(sim, gains, settings);
    printRaster("20x20 um, Y fast, 10 Hz", 20e-6, session.move(raster(1, 10.0, 20e-6, lines)));
  }
  {
    SimulatedSession session(sim, gains, settings);
    printRaster("10x10 um, X fast, 5 Hz", 10e-6, session.move(raster(0, 5.0, 10e-6, lines)));
  }
  std::printf("\ntrace RMS against line rate (%lld lines per raster, slow axis RAMP so that its steps do not limit the "
              "rate):\n",
              static_cast<long long>(sweep_lines));
  std::ofstream csv;
  if (!sweep_csv.empty()) {
    csv.open(sweep_csv);
    if (!csv) {
      std::fprintf(stderr, "path_bench: --sweep-csv %s: cannot write\n", sweep_csv.c_str());
      return 2;
    }
    csv.precision(9);
    csv << "kind,fast_axis,line_length_m,line_rate_hz,lines,accepted,trace_rms_mean_m,trace_rms_worst_m,"
           "trace_max_worst_m,straightness_worst_m,reason\n";
  }
  for (const auto& [fast, size] : {std::pair<int, double>{1, 20e-6}, std::pair<int, double>{0, 10e-6}}) {
    double accepted = 0.0;
    for (double rate : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0}) {
      SimulatedSession session(sim, gains, settings);
      char label[64];
      std::snprintf(label, sizeof(label), "%s fast, %.0f um, %5.1f Hz", fast == 0 ? "X" : "Y", size * kUm, rate);
      const auto o = session.move(raster(fast, rate, size, sweep_lines, 1));
      printRaster(label, size, o);
      if (csv.is_open()) csvRow(csv, "run", fast, size, rate, sweep_lines, &o, o.why_not);
      if (!o.accepted && accepted > 0.0) {
        // The axis's limit: the fastest rate the validation accepts (from the session's resting position), run.
        SimulatedSession limit_session(sim, gains, settings);
        std::string why_above = o.why_not;
        const double limit = fastestAccepted(limit_session.builder(), limit_session.latest().position,
                                             raster(fast, rate, size, sweep_lines, 1), accepted, rate, &why_above);
        std::printf("%s fast, %.0f um: fastest accepted line rate %.3f Hz; just above: %s\n", fast == 0 ? "X" : "Y",
                    size * kUm, limit, why_above.c_str());
        std::snprintf(label, sizeof(label), "%s fast, %.0f um, %5.2f Hz", fast == 0 ? "X" : "Y", size * kUm, limit);
        const auto at_limit = limit_session.move(raster(fast, limit, size, sweep_lines, 1));
        printRaster(label, size, at_limit);
        if (csv.is_open()) {
          csvRow(csv, "run", fast, size, limit, sweep_lines, &at_limit, at_limit.why_not);
          csvRow(csv, "limit", fast, size, limit, sweep_lines, nullptr, why_above);
        }
      }
      if (!o.accepted) break;
      accepted = rate;
    }
  }
  if (csv.is_open()) std::printf("wrote %s\n", sweep_csv.c_str());
  return 0;
}
