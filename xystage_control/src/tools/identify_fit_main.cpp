// xystage_identify_fit: run files (stage_identify, run_files.h) -> frequency responses -> continuous fit ->
// DIR/plant.yaml (config/plant.yaml's schema), DIR/frf.csv, DIR/fit_report.txt; and the gain per excitation
// amplitude. ROS-free. Exit codes: 0 written, 2 usage, 3 bad run file or a fit refused (the reason printed).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "command_line.h"
#include "xystage_control/identification/plant_report.h"
#include "xystage_control/identification/run_files.h"

using namespace xystage_control::identification;

namespace {

const char* const kUsage =
    "usage: xystage_identify_fit --run-x RUN.yaml --run-y RUN.yaml [--order M/N] [--nominal PLANT.yaml]\n"
    "                            [--amplitude-run RUN.yaml ...] [--min-coherence G2] --out DIR\n"
    "  --run-x, --run-y   the runs exciting x and y (RUN.yaml beside RUN.csv; same excitation band and period)\n"
    "  --order M/N        numerator / denominator order of both fits (default 3/4, as config/plant.yaml)\n"
    "  --nominal FILE     a plant.yaml to compare with (frf.csv, fit_report.txt) and to keep a coupling level from\n"
    "                     when the cross channel has no coherent point\n"
    "  --amplitude-run F  further runs (any axis, other amplitudes): their low-frequency gain is printed per amplitude\n"
    "  --min-coherence G2 coherence below which a point is not fitted (default 0.5; coupling uses 0.9)\n"
    "  --out DIR          writes DIR/plant.yaml, DIR/frf.csv, DIR/fit_report.txt (DIR created)\n"
    "example: xystage_identify_fit --run-x out/run_x.yaml --run-y out/run_y.yaml --nominal config/plant.yaml --out out\n";

int usage(const std::string& why) {
  std::fprintf(stderr, "xystage_identify_fit: %s\n%s", why.c_str(), kUsage);
  return 2;
}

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
  std::string run_x, run_y, nominal_path, out;
  std::vector<std::string> amplitude_runs;
  FitOptions fit;
  CommandLine args(argc, argv);
  try {
    while (args.next()) {
      if (args.isHelp()) {
        std::fputs(kUsage, stdout);
        return 0;
      } else if (args.is("--run-x")) {
        run_x = args.value();
      } else if (args.is("--run-y")) {
        run_y = args.value();
      } else if (args.is("--nominal")) {
        nominal_path = args.value();
      } else if (args.is("--out")) {
        out = args.value();
      } else if (args.is("--amplitude-run")) {
        amplitude_runs.push_back(args.value());
      } else if (args.is("--min-coherence")) {
        fit.min_coherence = args.number();
      } else if (args.is("--order")) {
        const std::string v = args.value();
        int m = -1, n = -1;
        char extra = 0;
        if (std::sscanf(v.c_str(), "%d/%d%c", &m, &n, &extra) != 2 || m < 0 || n < 1)
          return usage("--order must be M/N with M >= 0, N >= 1 (e.g. 3/4), not '" + v + "'");
        fit.numerator_order = m;
        fit.denominator_order = n;
      } else {
        return usage("unknown argument '" + args.current() + "'");
      }
    }
  } catch (const std::invalid_argument& e) {
    return usage(e.what());
  }
  if (run_x.empty() || run_y.empty() || out.empty()) return usage("--run-x, --run-y and --out are required");
  try {
    std::optional<NominalPlant> nominal;
    if (!nominal_path.empty()) nominal = readNominalPlant(nominal_path);
    const RunRecord rx = readRunFiles(run_x), ry = readRunFiles(run_y);
    if (std::abs(rx.excitation.sample_period - ry.excitation.sample_period) > 1e-12)
      throw std::invalid_argument("the runs have different sample periods");
    fit.sample_period = rx.excitation.sample_period;
    const RunResponse ex = estimateRun(rx), ey = estimateRun(ry);
    IdentifiedPlant p = identifyPlant(ex, ey, fit, nominal);
    p.sources = {run_x, run_y};
    std::vector<AmplitudeGain> gains{lowFrequencyGain(ex), lowFrequencyGain(ey)};
    for (const std::string& f : amplitude_runs) gains.push_back(lowFrequencyGain(estimateRun(readRunFiles(f))));
    const std::string table = amplitudeTable(gains, nominal);
    ::mkdir(out.c_str(), 0777);
    writeText(out + "/plant.yaml", plantYaml(p));
    writeText(out + "/frf.csv", frfCsv(p));
    writeText(out + "/fit_report.txt", fitReport(p) + "\n" + table);
    for (int a = 0; a < 2; ++a)
      std::printf("G%s%s: %s; max error 1 Hz-2 kHz %.3f %%, %.3f deg; DC gain %.4f um/V\n", a ? "y" : "x",
                  a ? "y" : "x", p.direct[a].summary.c_str(), p.direct[a].max_magnitude_error,
                  p.direct[a].max_phase_error, p.direct[a].model.dcGain() * 1e6);
    std::printf("cross coupling: yx %.2f dB, xy %.2f dB\n%s", p.yx_db, p.xy_db, table.c_str());
    std::printf("wrote %s/plant.yaml, %s/frf.csv, %s/fit_report.txt\n", out.c_str(), out.c_str(), out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xystage_identify_fit: %s\n", e.what());
    return 3;
  }
  return 0;
}
