// xystage_identify_fit: run files (stage_identify, run_files.h) -> frequency responses -> continuous fit ->
// DIR/plant.yaml (config/plant.yaml's schema), DIR/frf.csv, DIR/fit_report.txt; and the gain per excitation
// amplitude. With --hysteresis the runs' inputs pass through the hysteresis model first (a Hammerstein model, u -> H ->
// G: the response estimated is Y / H(U), the linear plant behind the hysteresis), and DIR/hysteresis.yaml is written
// as the model paired with that plant. ROS-free. Exit codes: 0 written, 2 usage, 3 bad run file or a fit refused (the reason printed).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "command_line.h"
#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/identification/plant_report.h"
#include "xystage_control/identification/run_files.h"

using namespace xystage_control::identification;

namespace {

const char* const kUsage =
    "usage: xystage_identify_fit --run-x RUN.yaml --run-y RUN.yaml [--order M/N] [--nominal PLANT.yaml]\n"
    "                            [--amplitude-run RUN.yaml ...] [--min-coherence G2] [--hysteresis FILE] --out DIR\n"
    "  --run-x, --run-y   the runs exciting x and y (RUN.yaml beside RUN.csv; same excitation band and period)\n"
    "  --order M/N        numerator / denominator order of both fits (default 3/4, as config/plant.yaml)\n"
    "  --nominal FILE     a plant.yaml to compare with (frf.csv, fit_report.txt) and to keep a coupling level from\n"
    "                     when the cross channel has no coherent point\n"
    "  --amplitude-run F  further runs (any axis, other amplitudes): their low-frequency gain is printed per amplitude\n"
    "  --min-coherence G2 coherence below which a point is not fitted (default 0.5; coupling uses 0.9)\n"
    "  --hysteresis FILE  a hysteresis.yaml (xystage_identify_hysteresis): each run's input u is replaced by the\n"
    "                     model's effective voltage H(u) before the estimate, so the fit is the linear plant G of\n"
    "                     u -> H -> G; writes DIR/hysteresis.yaml, the model with plant_dc_gain of the fitted G\n"
    "  --out DIR          writes DIR/plant.yaml, DIR/frf.csv, DIR/fit_report.txt (DIR created)\n"
    "example: xystage_identify_fit --run-x out/run_x.yaml --run-y out/run_y.yaml --nominal config/plant.yaml --out out\n";

std::string amplitudeTable(const std::vector<AmplitudeGain>& gains, const std::optional<NominalPlant>& nominal) {
  std::string s = "gain per excitation amplitude (low-frequency |G| of the excited channel):\n"
                  "  axis  amplitude        f (Hz)   gain (um/V)   vs nominal |G| there\n";
  for (const AmplitudeGain& g : gains) {
    char line[200];
    std::snprintf(line, sizeof(line), "  %s     %-14.4g %8.2f   %10.4f", g.axis == 0 ? "x" : "y", g.amplitude,
                  g.frequency, g.gain * 1e6);
    s += line;
    if (nominal) {
      double nom = 0.0;
      for (double f : g.frequencies) nom += std::abs(nominal->plant[g.axis].frequencyResponse(f));
      nom /= std::max<std::size_t>(1, g.frequencies.size());
      std::snprintf(line, sizeof(line), "   %+7.2f %%", 100.0 * (g.gain / nom - 1.0));
      s += line;
    }
    s += "\n";
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string run_x, run_y, nominal_path, out, hysteresis_path;
  std::vector<std::string> amplitude_runs;
  FitOptions fit;
  Tool tool{"xystage_identify_fit", kUsage, nullptr, nullptr, nullptr};
  tool.take = [&](CommandLine& args) {
    if (args.is("--run-x")) {
      run_x = args.value();
    } else if (args.is("--run-y")) {
      run_y = args.value();
    } else if (args.is("--nominal")) {
      nominal_path = args.value();
    } else if (args.is("--out")) {
      out = args.value();
    } else if (args.is("--amplitude-run")) {
      amplitude_runs.push_back(args.value());
    } else if (args.is("--hysteresis")) {
      hysteresis_path = args.value();
    } else if (args.is("--min-coherence")) {
      fit.min_coherence = args.number();
    } else if (args.is("--order")) {
      const std::string v = args.value();
      int m = -1, n = -1;
      char extra = 0;
      if (std::sscanf(v.c_str(), "%d/%d%c", &m, &n, &extra) != 2 || m < 0 || n < 1)
        throw std::invalid_argument("--order must be M/N with M >= 0, N >= 1 (e.g. 3/4), not '" + v + "'");
      fit.numerator_order = m;
      fit.denominator_order = n;
    } else {
      return false;
    }
    return true;
  };
  tool.missing = [&] {
    return run_x.empty() || run_y.empty() || out.empty() ? "--run-x, --run-y and --out are required" : "";
  };
  tool.run = [&] {
    std::optional<NominalPlant> nominal;
    if (!nominal_path.empty()) nominal = readNominalPlant(nominal_path);
    std::array<std::optional<xystage_control::hysteresis::HysteresisModel>, 2> models;
    if (!hysteresis_path.empty()) models = readHysteresisFile(hysteresis_path);
    // Without a model throughHysteresis returns the run as recorded.
    const auto read = [&](const std::string& path) { return throughHysteresis(readRunFiles(path), models); };
    const RunRecord rx = read(run_x), ry = read(run_y);
    if (std::abs(rx.excitation.sample_period - ry.excitation.sample_period) > 1e-12)
      throw std::invalid_argument("the runs have different sample periods");
    fit.sample_period = rx.excitation.sample_period;
    const RunResponse ex = estimateRun(rx), ey = estimateRun(ry);
    IdentifiedPlant p = identifyPlant(ex, ey, fit, nominal);
    p.sources = {run_x, run_y};
    if (!hysteresis_path.empty()) p.sources.push_back("inputs through the hysteresis model " + hysteresis_path);
    std::vector<AmplitudeGain> gains{lowFrequencyGain(ex), lowFrequencyGain(ey)};
    for (const std::string& f : amplitude_runs) gains.push_back(lowFrequencyGain(estimateRun(read(f))));
    const std::string table = amplitudeTable(gains, nominal);
    ::mkdir(out.c_str(), 0777);
    writeText(out + "/plant.yaml", plantYaml(p));
    writeText(out + "/frf.csv", frfCsv(p));
    writeText(out + "/fit_report.txt", fitReport(p) + "\n" + table);
    if (!hysteresis_path.empty()) {
      // The pair: H's effective volts are now the fitted G's (y = G(H(u))), which the controller checks.
      std::array<std::optional<HysteresisFit>, 2> paired;
      std::array<std::string, 2> sources;
      for (int a = 0; a < 2; ++a) {
        if (!models[a]) continue;
        paired[a] = HysteresisFit{};
        paired[a]->model = *models[a];
        paired[a]->model.plant_dc_gain = std::abs(p.direct[a].model.dcGain());
        sources[a] = hysteresis_path + ", paired with " + out + "/plant.yaml";
      }
      writeText(out + "/hysteresis.yaml", hysteresisYaml(paired, sources));
      std::printf("Hammerstein fit: every run's input passed through %s (x: %s, y: %s) before the estimate; the\n"
                  "plant below is the linear part G of u -> H -> G\n", hysteresis_path.c_str(),
                  models[0] ? "model" : "none", models[1] ? "model" : "none");
    }
    for (int a = 0; a < 2; ++a) {
      const FitResult& r = p.direct[a];
      std::printf("G%s%s: %s; DC gain %.4f um/V\n", a ? "y" : "x", a ? "y" : "x", r.summary.c_str(),
                  r.model.dcGain() * 1e6);
      std::printf("  against the measured frequency response, %g Hz - %g Hz: coherence-weighted RMS error %.2f %%, "
                  "max %.2f %%, %.2f deg; not checked against a known plant\n", fit.report_min, fit.report_max,
                  r.measured_weighted_error, r.measured_max_magnitude_error, r.measured_max_phase_error);
    }
    std::printf("cross coupling: yx %.2f dB, xy %.2f dB\n%s", p.yx_db, p.xy_db, table.c_str());
    std::printf("wrote %s/plant.yaml, %s/frf.csv, %s/fit_report.txt%s\n", out.c_str(), out.c_str(), out.c_str(),
                hysteresis_path.empty() ? "" : (", " + out + "/hysteresis.yaml").c_str());
    return 0;
  };
  return runTool(tool, argc, argv);
}
