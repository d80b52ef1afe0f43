// ident_bench: accuracy of the identification chain on the ROS-free simulator, without ROS.
// 1. Effects off except seeded mismatch and cross-coupling, seeds 1-3: a multisine (1 Hz - 2 kHz, 1 s period,
//    4 periods, 2 transient, 1 V at a 5 V bias) open loop on each axis, the other held at its bias; estimate,
//    fit, and compare with the simulator's TRUE plant (SimulatedStage::truePlant) from 1 Hz to 2 kHz.
// 2. Defaults (hysteresis, creep, noise, quantisation on): the gain per excitation amplitude (square wave, the
//    paper's signal, fundamental at 1 Hz) against the describing function measured with exact single sines.
// 3. Closing the loop (effects off except seeded mismatch, seeds 1-3): identify (stage_identify's multisine,
//    1 Hz-2 kHz, 1 V, 1 s x 5, 1 transient) -> fit -> gains (defaultGainSet, default GainDesign) and feedforward
//    (InverseModel) from the IDENTIFIED plant vs from the nominal one (config/plant.yaml = SimulatorConfig's
//    nominal); the 10 Hz 5 um p-p FF+FB sine of Table VI (config/experiments.yaml) on SimulatedSession, MTE and
//    RMSTE side by side; the identify -> fit -> tune wall time.
// 4. A hysteretic stage (every effect on), seeds 11, 17, 23: stage_identify's default sequence (triangle -> hysteresis
//    model -> multisine fitted through it -> tune, compensation on) vs the plain fit vs the shipped controller, on the
//    10 Hz FF+FB sine.
// Usage: ident_bench [--write-runs DIR] (also writes seed 1's runs as run files, for xystage_identify_fit);
//        ident_bench [--write-runs DIR] --hysteretic SEED,SEED,... (part 4 alone on those seeds; --write-runs before
//        it writes the first seed's triangle and 4 V multisine runs, for xystage_identify_hysteresis and
//        xystage_identify_fit --hysteresis);
//        ident_bench --true-plant SEED (prints the simulator's true plants for that seed, for checks from outside).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/identification/plant_report.h"
#include "xystage_control/identification/run_files.h"
#include "xystage_control/testing/simulated_run.h"
#include "xystage_control/identification/tuning.h"
#include "xystage_control/control/loop_design.h"
#include "xystage_control/testing/paper_experiments.h"
#include "xystage_control/testing/simulated_session.h"

using namespace xystage_control::identification;
using xystage_driver::DiscreteStateSpace;
using xystage_driver::SimulatedStage;
using xystage_driver::SimulatorConfig;
using xystage_driver::TransferFunction;

namespace {
constexpr double kTs = 5e-5;
constexpr double kBias = 5.0;

struct Error {
  double mag = 0.0, phase = 0.0;
};

Error compare(const TransferFunction& fit, const TransferFunction& truth, bool sampled) {
  Error e;
  const DiscreteStateSpace df = DiscreteStateSpace::zeroOrderHold(fit, kTs), dt = DiscreteStateSpace::zeroOrderHold(truth, kTs);
  for (int i = 0; i < 400; ++i) {
    const double f = std::pow(2000.0, i / 399.0);
    const std::complex<double> r =
        sampled ? xystage_control::discreteFrequencyResponse(df, f, kTs) / xystage_control::discreteFrequencyResponse(dt, f, kTs)
                : fit.frequencyResponse(f) / truth.frequencyResponse(f);
    e.mag = std::max(e.mag, 100.0 * std::abs(std::abs(r) - 1.0));
    e.phase = std::max(e.phase, std::abs(std::arg(r)) * 180.0 / M_PI);
  }
  return e;
}

ExcitationSpec multisine(double f_max = 2000.0) {
  ExcitationSpec s;
  s.kind = ExcitationKind::kMultisine;
  s.amplitude = 1.0;
  s.f_min = 1.0;
  s.f_max = f_max;
  s.period = 1.0;
  s.periods = 4;
  s.transient_periods = 2;
  s.crest_factor = 1.8;
  return s;
}

/// |Y/U| at f of a single sine of amplitude a around the bias on axis x, after `settle` periods (describing function).
double describingFunction(const SimulatorConfig& c, double a, double f, int settle, int periods) {
  SimulatedStage stage(c);
  std::string why;
  stage.open(&why);
  const std::size_t n = static_cast<std::size_t>(std::llround(1.0 / (f * kTs)));
  std::complex<double> su(0, 0), sy(0, 0);
  xystage_driver::DeviceReading r;
  for (std::size_t k = 0; k < n * static_cast<std::size_t>(settle + periods); ++k) {
    stage.read(r);
    const double ph = 2 * M_PI * double(k % n) / double(n);
    const xystage_driver::AxisArray u{kBias + a * std::sin(ph), kBias};
    stage.write(u);
    if (k >= n * static_cast<std::size_t>(settle)) {
      su += (u[0] - kBias) * std::polar(1.0, -ph);
      sy += r.position[0] * std::polar(1.0, -ph);
    }
  }
  return std::abs(sy / su);
}
/// Part 3: the Table VI 10 Hz FF+FB sine with gains and feedforward from the identified vs the nominal plant.
void closingTheLoop() {
  using xystage_control::GainDesign;
  using xystage_control::PidParameters;
  using xystage_control::PidParameterSet;
  using xystage_control::SimulatedSession;
  const xystage_control::ExperimentTable table =
      xystage_control::ExperimentTable::load(xystage_control::defaultExperimentsFile());
  const xystage_control::TrajectoryRequest& sine = table.at("table6_sine_10hz_ffb").request;
  std::printf("\n3. closing the loop: identify (multisine, 1 s x 5, 1 transient, 5 V bias, the amplitude and band of\n"
              "   each block) -> fit 3/4 -> gains (defaultGainSet,\n"
              "   crossover %.0f Hz, phase margin %.0f deg) and feedforward (InverseModel) from the IDENTIFIED plant vs\n"
              "   from the nominal (config/plant.yaml); %s: %.0f Hz %.0f um p-p FF+FB on X (Table VI)\n\n",
              GainDesign{}.crossover_frequency, GainDesign{}.phase_margin, "table6_sine_10hz_ffb", sine.frequency,
              2 * sine.amplitude * 1e6);
  std::printf("effects           seed | DC gain X um/V: true  ident  nominal | kp X V/um: ident nominal | MTE nm: ident"
              "  nominal | RMSTE nm: ident  nominal | identify+fit+tune s\n");
  const xystage_control::TrajectorySettings settings;
  struct Setting {
    double amplitude, f_max;
  };
  // stage_identify's defaults (its smallest amplitude), and its largest amplitude over the wide band.
  for (const Setting setting : {Setting{1.0, 2000.0}, Setting{4.0, 2000.0}, Setting{1.0, 8000.0}}) {
  {
    ExcitationSpec spec = multisine(setting.f_max);
    spec.crest_factor = 0.0;
    spec.amplitude = setting.amplitude;
    const Excitation e = generateExcitation(spec);
    double step = 0.0;
    for (std::size_t k = 1; k < e.samples.size(); ++k) step = std::max(step, std::abs(e.samples[k] - e.samples[k - 1]));
    std::printf("-- identification: %.0f V peak, 1 Hz - %.0f Hz (largest step %.3f V/sample; the goal's limit:\n"
                "   trajectory/max_command_step, 1 V)\n", setting.amplitude, setting.f_max, step);
  }
  for (int effects = 0; effects < 3; ++effects)
  for (std::uint64_t seed : {1, 2, 3}) {
    const char* const names[3] = {"mismatch", "+noise,quant.", "defaults"};
    SimulatorConfig c = SimulatorConfig::ideal();
    c.seed = seed;
    c.mismatch.enabled = true;
    if (effects >= 1) c.noise.enabled = c.quantisation.enabled = true;
    if (effects == 2) {
      if (seed > 1) break;
      c = SimulatorConfig();
      c.seed = seed;
    }
    c.initial_voltage = {kBias, kBias};
    const auto w0 = std::chrono::steady_clock::now();
    ExcitationSpec spec = multisine(setting.f_max);
    spec.crest_factor = 0.0;
    spec.amplitude = setting.amplitude;
    spec.periods = 5;
    spec.transient_periods = 1;
    SimulatedStage stage(c);
    const RunRecord rx = simulateOpenLoopRun(stage, spec, 0, {kBias, kBias});
    const RunRecord ry = simulateOpenLoopRun(stage, spec, 1, {kBias, kBias});
    NominalPlant nominal;
    nominal.plant = c.nominal;
    IdentifiedPlant p;
    try {
      p = identifyPlant(estimateRun(rx), estimateRun(ry), FitOptions{}, nominal);
    } catch (const FitError& e) {
      std::printf("%-14s     %d  | refused: %.150s...\n", names[effects], int(seed), e.what());
      continue;
    }
    const std::array<TransferFunction, 2> identified{p.direct[0].model, p.direct[1].model};
    const std::array<AxisTuning, 2> tuned = tunePlant(identified, kTs, TuneOptions{});
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const PidParameterSet from_ident{PidParameters::make(tuned[0].gains, kTs), PidParameters::make(tuned[1].gains, kTs)};
    const PidParameterSet from_nominal = xystage_control::defaultGainSet(c.nominal, kTs, GainDesign{});
    double mte[2], rms[2];
    bool accepted[2];
    for (int which = 0; which < 2; ++which) {
      SimulatedSession session(c, which == 0 ? from_ident : from_nominal, settings, kBias,
                               which == 0 ? &identified : nullptr);
      const auto o = session.move(sine);
      accepted[which] = o.accepted;
      if (!o.accepted) std::printf("(%s: move refused: %s)\n", which == 0 ? "identified" : "nominal", o.why_not.c_str());
      mte[which] = o.result.max_tracking_error[0];
      rms[which] = o.result.rms_tracking_error[0];
    }
    std::printf("%-14s     %d  |              %6.4f %6.4f %6.4f  |        %6.3f %6.3f   |  %9.3g %8.4f  | %9.3g %8.4f   |  %5.2f\n",
                names[effects], int(seed), stage.truePlant(0).dcGain() * 1e6, identified[0].dcGain() * 1e6,
                c.nominal[0].dcGain() * 1e6, from_ident[0].gains.kp / 1e6, from_nominal[0].gains.kp / 1e6, mte[0] * 1e9,
                mte[1] * 1e9, rms[0] * 1e9, rms[1] * 1e9, wall);
    if (!accepted[0] || !accepted[1]) std::printf("                        (a refused move's figures are 0)\n");
  }
  }
}

/// Part 4: a hysteretic stage (every simulator effect on), stage_identify's default sequence against the plain one.
/// Hammerstein: a 0.1 Hz 0-10 V triangle per axis -> Prandtl-Ishlinskii model H (output error through the nominal
/// plant, as xystage_identify_hysteresis) -> the multisine runs with u replaced by H(u) -> fit -> tune; the
/// feedforward inverts the fitted G, then H. Plain: the multisine runs fitted as recorded, no hysteresis model.
/// Shipped: config/plant.yaml's gains and feedforward, no compensation. Table VI's 10 Hz 5 um p-p FF+FB sine on X.
void hystereticStage(const std::vector<std::uint64_t>& seeds, const std::string& write_dir = "") {
  using xystage_control::GainDesign;
  using xystage_control::PidParameters;
  using xystage_control::PidParameterSet;
  using xystage_control::SimulatedSession;
  const xystage_control::ExperimentTable table =
      xystage_control::ExperimentTable::load(xystage_control::defaultExperimentsFile());
  const xystage_control::TrajectoryRequest& sine = table.at("table6_sine_10hz_ffb").request;
  const xystage_control::TrajectorySettings settings;
  std::printf("\n4. hysteretic stage (simulator defaults: hysteresis, creep, mismatch, noise, quantisation), 10 Hz 5 um\n"
              "   p-p FF+FB sine on X (table6_sine_10hz_ffb). hammerstein: 0.1 Hz 0-10 V triangle -> hysteresis model\n"
              "   H, multisine fitted from H(u) (stage_identify's default); plain: multisine fitted from u; shipped:\n"
              "   config/plant.yaml's controller. Fit errors: continuous fit vs SimulatedStage::truePlant, 1 Hz - 2 kHz\n\n");
  std::printf("shipped+H: the shipped controller with the triangle's hysteresis model (no new plant fit)\n\n");
  std::printf("seed | multisine    | fit Gxx vs true: plain  hammerstein | MTE X nm: shipped shipped+H plain hammerstein"
              " | RMSTE X nm: shipped shipped+H plain hammerstein | DC/nominal: true X, fit x, y\n");
  struct Setting {
    double amplitude, f_max;
  };
  for (const std::uint64_t seed : seeds) {
    SimulatorConfig c;
    c.seed = seed;
    c.initial_voltage = {kBias, kBias};
    ExcitationSpec triangle;
    triangle.kind = ExcitationKind::kTriangle;
    triangle.amplitude = 5.0;
    triangle.period = 10.0;
    triangle.periods = 2;
    triangle.transient_periods = 1;
    std::array<std::optional<xystage_control::hysteresis::HysteresisModel>, 2> models;
    SimulatedStage stage(c);
    for (int a = 0; a < 2; ++a) {
      const RunRecord run = simulateOpenLoopRun(stage, triangle, a, {kBias, kBias});
      if (!write_dir.empty() && seed == seeds.front()) writeRunFiles(run, write_dir + (a ? "/y" : "/x") + "_triangle_5V");
      models[a] = fitHysteresisRun(run, c.nominal[a]).model;
    }
    const PidParameterSet shipped_gains = xystage_control::defaultGainSet(c.nominal, kTs, GainDesign{});
    SimulatedSession shipped(c, shipped_gains, settings, kBias);
    const auto o_shipped = shipped.move(sine);
    SimulatedSession shipped_h(c, shipped_gains, settings, kBias);  // the shipped plant with the hysteresis inverse
    for (int a = 0; a < 2; ++a) shipped_h.setHysteresis(a, models[a]);
    const auto o_shipped_h = shipped_h.move(sine);
    if (!o_shipped_h.accepted) std::printf("  (shipped+H: move refused: %s)\n", o_shipped_h.why_not.c_str());
    for (const Setting setting : {Setting{1.0, 8000.0}, Setting{4.0, 2000.0}}) {
      ExcitationSpec spec = multisine(setting.f_max);
      spec.crest_factor = 0.0;
      spec.amplitude = setting.amplitude;
      spec.periods = 5;
      spec.transient_periods = 1;
      const RunRecord rx = simulateOpenLoopRun(stage, spec, 0, {kBias, kBias});
      const RunRecord ry = simulateOpenLoopRun(stage, spec, 1, {kBias, kBias});
      if (!write_dir.empty() && seed == seeds.front() && setting.amplitude == 4.0) {
        writeRunFiles(rx, write_dir + "/x_multisine_4V");
        writeRunFiles(ry, write_dir + "/y_multisine_4V");
      }
      NominalPlant nominal;
      nominal.plant = c.nominal;
      double mte[2] = {0, 0}, rms[2] = {0, 0};
      Error err[2];
      std::array<double, 2> dc_ratio{0.0, 0.0};  // hammerstein fit's G(0) / nominal G(0), per axis
      for (int which = 0; which < 2; ++which) {
        const bool hammerstein = which == 1;
        IdentifiedPlant p;
        try {
          p = hammerstein ? identifyPlant(estimateRun(throughHysteresis(rx, models)),
                                          estimateRun(throughHysteresis(ry, models)), FitOptions{}, nominal)
                          : identifyPlant(estimateRun(rx), estimateRun(ry), FitOptions{}, nominal);
        } catch (const FitError& e) {
          std::printf("  %s fit refused: %.150s\n", hammerstein ? "hammerstein" : "plain", e.what());
          continue;
        }
        const std::array<TransferFunction, 2> identified{p.direct[0].model, p.direct[1].model};
        err[which] = compare(identified[0], stage.truePlant(0), false);
        if (hammerstein)
          for (int a = 0; a < 2; ++a) dc_ratio[a] = identified[a].dcGain() / c.nominal[a].dcGain();
        const std::array<AxisTuning, 2> tuned = tunePlant(identified, kTs, TuneOptions{});
        const PidParameterSet gains{PidParameters::make(tuned[0].gains, kTs), PidParameters::make(tuned[1].gains, kTs)};
        SimulatedSession session(c, gains, settings, kBias, &identified);
        if (hammerstein)
          for (int a = 0; a < 2; ++a) session.setHysteresis(a, models[a]);
        const auto o = session.move(sine);
        if (!o.accepted) std::printf("  (%s: move refused: %s)\n", hammerstein ? "hammerstein" : "plain", o.why_not.c_str());
        mte[which] = o.result.max_tracking_error[0];
        rms[which] = o.result.rms_tracking_error[0];
      }
      std::printf(" %3d | %.0f V, %4.0f Hz | %6.2f %% %5.2f deg  %6.2f %% %5.2f deg |   %6.2f  %6.2f  %6.2f  %6.2f   |"
                  "     %6.2f  %6.2f  %6.2f  %6.2f   | %.4f %.4f %.4f\n",
                  int(seed), setting.amplitude, setting.f_max, err[0].mag, err[0].phase, err[1].mag, err[1].phase,
                  o_shipped.result.max_tracking_error[0] * 1e9, o_shipped_h.result.max_tracking_error[0] * 1e9,
                  mte[0] * 1e9, mte[1] * 1e9, o_shipped.result.rms_tracking_error[0] * 1e9,
                  o_shipped_h.result.rms_tracking_error[0] * 1e9, rms[0] * 1e9, rms[1] * 1e9,
                  stage.truePlant(0).dcGain() / c.nominal[0].dcGain(), dc_ratio[0], dc_ratio[1]);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string write_dir;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--write-runs" && i + 1 < argc) write_dir = argv[++i];
    else if (std::string(argv[i]) == "--hysteretic" && i + 1 < argc) {
      // Part 4 alone, on the given seeds (comma-separated).
      std::vector<std::uint64_t> seeds;
      for (std::string list = argv[++i]; !list.empty();) {
        const std::size_t comma = list.find(',');
        seeds.push_back(std::strtoull(list.substr(0, comma).c_str(), nullptr, 10));
        list = comma == std::string::npos ? "" : list.substr(comma + 1);
      }
      hystereticStage(seeds, write_dir);
      return 0;
    }
    else if (std::string(argv[i]) == "--true-plant" && i + 1 < argc) {
      // For checks from outside (a plant.yaml identified through ROS against the simulator's truth): the true
      // (mismatched) plants of the simulator's default mismatch bounds for that seed, as YAML flow sequences.
      SimulatorConfig c;
      c.seed = std::strtoull(argv[++i], nullptr, 10);
      SimulatedStage stage(c);
      for (int a = 0; a < 2; ++a) {
        const TransferFunction t = stage.truePlant(a);
        std::printf("%s:\n  numerator: [", a == 0 ? "x" : "y");
        for (std::size_t k = 0; k < t.numerator().size(); ++k) std::printf("%s%.17g", k ? ", " : "", t.numerator()[k]);
        std::printf("]\n  denominator: [");
        for (std::size_t k = 0; k < t.denominator().size(); ++k) std::printf("%s%.17g", k ? ", " : "", t.denominator()[k]);
        std::printf("]\n");
      }
      return 0;
    } else {
      std::fprintf(stderr, "usage: ident_bench [--write-runs DIR] | --true-plant SEED | --hysteretic SEED,SEED,...\n");
      return 2;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("1. linear plant (effects off except seeded mismatch and cross-coupling), multisine 1 Hz - f_max, 1 V\n"
              "   peak, 1 s period x 4 (2 transient), bias 5 V; errors of the continuous fit vs SimulatedStage::truePlant\n"
              "   and of its ZOH discretisation vs the true plant's, max over 1 Hz - 2 kHz. f_max 2 kHz: the band of\n"
              "   the metric only; f_max 8 kHz: the wide band that places the pair near the Nyquist frequency\n\n");
  std::printf("f_max Hz | largest step V/sample | seed | axis | fit vs true G(jw): mag %%  phase deg | sampled G(z): mag %%  phase deg | coupling dB (true)\n");
  for (double f_max : {2000.0, 8000.0}) {
  double step = 0.0;
  {
    const Excitation e = generateExcitation(multisine(f_max));
    for (std::size_t k = 1; k < e.samples.size(); ++k) step = std::max(step, std::abs(e.samples[k] - e.samples[k - 1]));
  }
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    SimulatorConfig c = SimulatorConfig::ideal();
    c.seed = seed;
    c.mismatch.enabled = true;
    c.cross_coupling.enabled = true;
    c.initial_voltage = {kBias, kBias};
    SimulatedStage stage(c);
    const RunRecord rx = simulateOpenLoopRun(stage, multisine(f_max), 0, {kBias, kBias});
    const RunRecord ry = simulateOpenLoopRun(stage, multisine(f_max), 1, {kBias, kBias});
    if (!write_dir.empty() && seed == 1 && f_max == 2000.0) {
      writeRunFiles(rx, write_dir + "/run_x");
      writeRunFiles(ry, write_dir + "/run_y");
    }
    FitOptions o;
    const IdentifiedPlant p = identifyPlant(estimateRun(rx), estimateRun(ry), o, std::nullopt);
    const xystage_driver::AxisArray k = stage.crossCouplingGains();  // k[0]: x from y (xy), k[1]: y from x (yx)
    for (int a = 0; a < 2; ++a) {
      const Error cont = compare(p.direct[a].model, stage.truePlant(a), false);
      const Error samp = compare(p.direct[a].model, stage.truePlant(a), true);
      const double level = a == 0 ? p.yx_db : p.xy_db;
      const double truth = 20.0 * std::log10(a == 0 ? k[1] : k[0]);
      std::printf("  %5.0f  |        %6.3f         |  %d   |  %s   |            %6.3f      %6.3f |            %7.4f   %7.4f | %s %7.3f (%6.2f)\n",
                  f_max, step, int(seed), a == 0 ? "x" : "y", cont.mag, cont.phase, samp.mag, samp.phase, a == 0 ? "yx" : "xy",
                  level, truth);
    }
  }
  }
  const double t1 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("\n2. defaults (hysteresis, creep, noise, quantisation on), seed 1, X axis at a 5 V bias: gain at 1 Hz of\n"
              "   a square wave (the paper's signal; periodic estimator at its fundamental, 1 s period x 4, 2\n"
              "   transient) and of a multisine of the same peak (mean of its lowest three lines, 1-3 Hz) vs the\n"
              "   describing function (exact 1 Hz sine of that amplitude, 2 periods settled, 2 measured)\n\n");
  SimulatorConfig d;  // defaults
  d.seed = 1;
  d.initial_voltage = {kBias, kBias};
  const double linear = std::abs(SimulatedStage(d).truePlant(0).frequencyResponse(1.0));
  std::printf("amplitude V | square um/V | sine DF um/V | square vs DF | multisine um/V (f Hz) | square vs linear true |G(1 Hz)| %.4f um/V\n",
              linear * 1e6);
  for (double a : {0.5, 1.0, 2.0, 4.0}) {
    ExcitationSpec sq;
    sq.kind = ExcitationKind::kSquare;
    sq.amplitude = a;
    sq.f_min = 1.0;
    sq.f_max = 1.5;  // the fundamental only
    sq.period = 1.0;
    sq.periods = 4;
    sq.transient_periods = 2;
    SimulatedStage s1(d);
    const AmplitudeGain g_sq = lowFrequencyGain(estimateRun(simulateOpenLoopRun(s1, sq, 0, {kBias, kBias})));
    ExcitationSpec ms = multisine();
    ms.amplitude = a;
    SimulatedStage s2(d);
    const AmplitudeGain g_ms = lowFrequencyGain(estimateRun(simulateOpenLoopRun(s2, ms, 0, {kBias, kBias})));
    const double df = describingFunction(d, a, 1.0, 2, 2);
    std::printf("   %4.1f     |   %7.4f   |   %7.4f    |   %+6.2f %%   |   %7.4f (%4.2f)      |  %+6.2f %%\n", a,
                g_sq.gain * 1e6, df * 1e6, 100.0 * (g_sq.gain / df - 1.0), g_ms.gain * 1e6, g_ms.frequency,
                100.0 * (g_sq.gain / linear - 1.0));
  }
  const double t2 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  closingTheLoop();
  const double t3 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  hystereticStage({11, 17, 23});
  const double t4 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\nwall time: part 1 %.1f s, part 2 %.1f s, part 3 %.1f s, part 4 %.1f s, total %.1f s\n", t1, t2 - t1,
              t3 - t2, t4 - t3, t4);
  return 0;
}
