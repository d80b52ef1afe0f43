// xystage_identify_hysteresis: the open-loop triangle runs of a run folder (IDENTIFY with EXCITATION_TRIANGLE,
// written by stage_identify; run_files.h) -> a Prandtl-Ishlinskii model per axis -> hysteresis.yaml (hysteresis_fit.h).
// Prints, per axis, the recorded loop width and the width the fit predicts after compensation. ROS-free.
// A fit that fails on one axis (the optimiser, or a run that cannot give a model) keeps the other axis's model.
// Exit codes: 0 written, 2 usage, 3 bad run or plant file, no triangle run, or no axis fitted (the reason printed),
// 4 written with one axis's model only (the other's failure printed).
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "command_line.h"
#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/identification/plant_report.h"
#include "xystage_control/identification/run_files.h"

using namespace xystage_control::identification;

namespace {

const char* const kUsage =
    "usage: xystage_identify_hysteresis RUN_DIR|RUN.yaml --plant PLANT.yaml --out FILE [--plays N]\n"
    "  RUN_DIR        a folder of run files: every open-loop run with excitation kind 'triangle' is fitted (one per\n"
    "                 axis; record it with IDENTIFY, excitation TRIANGLE, 0.01 Hz, bias 5 V, amplitude 5 V, 2 cycles)\n"
    "  --plant FILE   the plant.yaml the controller uses: its DC gain turns position into effective voltage, and the\n"
    "                 fit passes the model's output through its dynamics (so any triangle rate is fitted right)\n"
    "  --out FILE     the hysteresis.yaml to write (beside the plant file; feedforward/hysteresis_file)\n"
    "  --plays N      play operators of the model (default 20)\n"
    "example: xystage_identify_hysteresis out/ident --plant config/plant.yaml --out config/hysteresis.yaml\n";

bool isTriangleRun(const std::string& path) {
  try {
    const YAML::Node root = YAML::LoadFile(path);
    return root.IsMap() && root["excitation"] && root["excitation"].IsMap() && root["excitation"]["kind"] &&
           root["excitation"]["kind"].as<std::string>() == "triangle";
  } catch (const YAML::Exception&) {
    return false;
  }
}

std::vector<std::string> triangleRuns(const std::string& where) {
  struct stat st {};
  if (::stat(where.c_str(), &st) != 0) throw std::invalid_argument(where + ": no such file or folder");
  if (!S_ISDIR(st.st_mode)) return {where};
  std::vector<std::string> runs;
  if (DIR* d = ::opendir(where.c_str())) {
    while (dirent* e = ::readdir(d)) {
      const std::string name = e->d_name;
      if (name.size() > 5 && name.compare(name.size() - 5, 5, ".yaml") == 0 && isTriangleRun(where + "/" + name))
        runs.push_back(where + "/" + name);
    }
    ::closedir(d);
  }
  std::sort(runs.begin(), runs.end());
  return runs;
}

}  // namespace

int main(int argc, char** argv) {
  std::string where, plant_path, out;
  HysteresisFitOptions options;
  Tool tool{"xystage_identify_hysteresis", kUsage, nullptr, nullptr, nullptr};
  tool.take = [&](CommandLine& args) {
    if (args.is("--plant")) {
      plant_path = args.value();
    } else if (args.is("--out")) {
      out = args.value();
    } else if (args.is("--plays")) {
      options.plays = args.integer();
    } else if (args.isPositional() && where.empty()) {
      where = args.current();
    } else {
      return false;
    }
    return true;
  };
  tool.missing = [&] {
    return where.empty() || plant_path.empty() || out.empty() ? "RUN_DIR, --plant and --out are required" : "";
  };
  tool.run = [&] {
    const NominalPlant plant = readNominalPlant(plant_path);
    const std::vector<std::string> runs = triangleRuns(where);
    if (runs.empty()) throw std::invalid_argument(where + ": no open-loop run with excitation kind 'triangle'");
    std::vector<RunRecord> records;
    for (const std::string& path : runs) records.push_back(readRunFiles(path));
    const HysteresisFits result = fitHysteresisRuns(records, plant.plant, options);
    for (int a = 0; a < 2; ++a) {
      if (!result.failures[a].empty()) {
        std::printf("%s axis (%s): FAILED: %s\n", a ? "y" : "x", result.sources[a].c_str(), result.failures[a].c_str());
        continue;
      }
      if (!result.fits[a]) continue;
      const HysteresisFit& f = *result.fits[a];
      const double g = plant.plant[a].dcGain();
      std::printf("%s axis (%s): %zu samples fitted from sample %zu, %d plays, a0 %.4f, output error through the "
                  "plant's dynamics, %s\n", a ? "y" : "x",
                  result.sources[a].c_str(), f.rows, f.first_sample, options.plays, f.model.gain, f.solver.c_str());
      std::printf("  fit RMS residual %.4g V effective (%.3g nm), max %.4g V\n", f.rms_residual,
                  f.rms_residual * g * 1e9, f.max_residual);
      std::printf("  loop width: recorded %.3f %% of the range; predicted after compensation %.3f %%\n",
                  100.0 * f.loop_width_before, 100.0 * f.predicted_loop_width_after);
    }
    if (!result.fits[0] && !result.fits[1]) throw std::invalid_argument("no axis could be fitted (above); nothing written");
    writeText(out, hysteresisYaml(result.fits, result.sources));
    for (int a = 0; a < 2; ++a)
      if (!result.failures[a].empty()) {
        std::printf("wrote %s with the %s axis's model only: the %s axis's fit failed (above), so it has no "
                    "compensation; record its triangle again or refit with another --plays\n",
                    out.c_str(), a ? "x" : "y", a ? "y" : "x");
        return 4;
      }
    std::printf("wrote %s\n", out.c_str());
    return 0;
  };
  return runTool(tool, argc, argv);
}
