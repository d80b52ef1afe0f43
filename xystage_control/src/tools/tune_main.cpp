// xystage_tune: a plant YAML (config/plant.yaml's schema, e.g. xystage_identify_fit's) -> PI gains by the
// controller's rule, optional notches, achieved margins, and a controller YAML (config/controller.yaml's schema).
// ROS-free. Exit codes: 0 done, 2 usage, 3 bad plant file or no gains.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "command_line.h"
#include "xystage_control/identification/fit.h"
#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/identification/plant_report.h"
#include "xystage_control/identification/tuning.h"
#include "xystage_params/config_error.h"

using namespace xystage_control::identification;

namespace {

const char* const kUsage =
    "usage: xystage_tune PLANT.yaml [--crossover HZ] [--phase-margin DEG] [--notch] [--base CONTROLLER.yaml]\n"
    "                    [--hysteresis FILE] (--out FILE | --dry-run)\n"
    "  PLANT.yaml          config/plant.yaml's schema (xystage_identify_fit writes DIR/plant.yaml)\n"
    "  --crossover HZ      open-loop 0 dB crossover (default 100, as config/controller.yaml)\n"
    "  --phase-margin DEG  phase margin at the crossover (default 65)\n"
    "  --notch             notches on lightly damped pole pairs (zeta < 0.3) above the crossover, below Nyquist\n"
    "  --base FILE         controller.yaml whose other sections (trajectory, ...) are copied (default\n"
    "                      config/controller.yaml, relative to the current folder)\n"
    "  --hysteresis FILE   hysteresis.yaml paired with PLANT.yaml (xystage_identify_fit --hysteresis): written as\n"
    "                      feedforward/hysteresis_file (absolute), its plant_dc_gain checked against PLANT.yaml\n"
    "  --out FILE          write the controller YAML; --dry-run: print gains and margins only\n"
    "example: xystage_tune out/plant.yaml --out out/controller.yaml\n";

}  // namespace

int main(int argc, char** argv) {
  std::string plant_path, out, base = "config/controller.yaml", hysteresis_path;
  bool dry_run = false;
  TuneOptions o;
  Tool tool{"xystage_tune", kUsage, nullptr, nullptr, nullptr};
  tool.take = [&](CommandLine& args) {
    if (args.is("--crossover")) {
      o.design.crossover_frequency = args.number();
    } else if (args.is("--phase-margin")) {
      o.design.phase_margin = args.number();
    } else if (args.is("--notch")) {
      o.notches = true;
    } else if (args.is("--base")) {
      base = args.value();
    } else if (args.is("--hysteresis")) {
      hysteresis_path = args.value();
    } else if (args.is("--out")) {
      out = args.value();
    } else if (args.is("--dry-run")) {
      dry_run = true;
    } else if (args.isPositional() && plant_path.empty()) {
      plant_path = args.current();
    } else {
      return false;
    }
    return true;
  };
  tool.missing = [&]() -> std::string {
    if (plant_path.empty()) return "the plant YAML is required";
    if (dry_run == !out.empty()) return "give exactly one of --out FILE and --dry-run";
    return "";
  };
  tool.run = [&] {
    const NominalPlant plant = readNominalPlant(plant_path);
    for (int a = 0; a < 2; ++a)
      for (std::complex<double> p : polynomialRoots(plant.plant[a].denominator()))
        if (!(p.real() < 0.0))
          throw std::invalid_argument(plant_path + ": nominal_plant/" + (a ? "y" : "x") +
                                      "/denominator: unstable (a pole with Re >= 0)");
    const std::array<AxisTuning, 2> t = tunePlant(plant.plant, plant.sample_period, o);
    for (int a = 0; a < 2; ++a) {
      std::printf("%s: kp %.4e V/m, ki %.4e V/(m s); %s\n", a ? "y" : "x", t[a].gains.kp, t[a].gains.ki,
                  xystage_control::describeMargins(t[a].margins).c_str());
      for (const std::string& n : t[a].notes) std::printf("   %s\n", n.c_str());
      const std::string shortfall = xystage_control::marginShortfall(t[a].margins, xystage_control::MarginRequirement{});
      if (!shortfall.empty()) std::printf("   WARNING: %s (the controller refuses these gains unless allow_unstable_gains)\n", shortfall.c_str());
    }
    if (!hysteresis_path.empty()) {
      char* absolute = ::realpath(hysteresis_path.c_str(), nullptr);
      if (absolute == nullptr) throw std::invalid_argument(hysteresis_path + ": no such file");
      hysteresis_path = absolute;
      std::free(absolute);
      const auto models = readHysteresisFile(hysteresis_path);
      for (int a = 0; a < 2; ++a) {
        if (!models[a] || !(models[a]->plant_dc_gain > 0.0)) continue;
        const double own = std::abs(plant.plant[a].dcGain()), theirs = models[a]->plant_dc_gain;
        if (std::abs(theirs / own - 1.0) > 0.01)  // the controller's own check, said before it refuses at start-up
          throw std::invalid_argument(hysteresis_path + ": hysteresis/" + (a ? "y" : "x") + "/plant_dc_gain " +
                                      std::to_string(theirs) + " m/V is more than 1 % from " + plant_path +
                                      "'s G(0) " + std::to_string(own) +
                                      " m/V: fit the plant through this model (xystage_identify_fit --hysteresis)");
      }
      std::printf("feedforward: the hysteresis inverse of %s (x: %s, y: %s) in front of the plant's inverse\n",
                  hysteresis_path.c_str(), models[0] ? "model" : "none", models[1] ? "model" : "none");
    }
    if (!out.empty()) {
      writeText(out, controllerYaml(t, o, base, plant_path, hysteresis_path));
      std::printf("wrote %s\n", out.c_str());
    } else {
      std::printf("dry run: nothing written\n");
    }
    return 0;
  };
  return runTool(tool, argc, argv);
}
