// paper_tables: prints Tables II, III (stiffness-matrix column), IV (analytical column), Eq. (35) and the
// Sec. IV design checks of Lai, Gu & Zhu (2012) beside this model's values, with the relative error.
// Usage: rosrun xystage_model paper_tables [--geometry stage_geometry.yaml] [--model model.yaml] [--optimize]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

#include <ros/package.h>

#include "xystage_model/config.h"
#include "xystage_model/design.h"
#include "xystage_model/stage_model.h"

using namespace xystage_model;

namespace {
void row(const char* name, double paper, double model, const char* unit) {
  const double error = paper != 0.0 ? (model - paper) / paper * 100.0 : 0.0;
  std::printf("  %-28s %12.4g %12.4g  %-10s %+8.2f %%\n", name, paper, model, unit, error);
}

void header(const char* title) {
  std::printf("\n%s\n  %-28s %12s %12s  %-10s %9s\n", title, "quantity", "paper", "model", "unit", "error");
}

double modeFrequency(const std::vector<Mode>& modes, Motion motion, double min_fraction) {
  const Mode* m = lowestMode(modes, {motion}, min_fraction);
  return m ? m->frequency : std::nan("");
}

// The stack's config folder: $XYSTAGE_CONFIG_DIR, else xystage_bringup's config/ as ROS finds it (devel or
// install space alike); "" when neither is there.
std::string configDir() {
  if (const char* dir = std::getenv("XYSTAGE_CONFIG_DIR")) return dir;
  const std::string bringup = ros::package::getPath("xystage_bringup");
  return bringup.empty() ? "" : bringup + "/config";
}
}  // namespace

int main(int argc, char** argv) {
  const std::string config_dir = configDir();
  std::string geometry_path = config_dir + "/stage_geometry.yaml";
  std::string model_path = config_dir + "/model.yaml";
  bool optimize = false, all_modes = false, bodies = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--geometry") && i + 1 < argc)
      geometry_path = argv[++i];
    else if (!std::strcmp(argv[i], "--model") && i + 1 < argc)
      model_path = argv[++i];
    else if (!std::strcmp(argv[i], "--optimize"))
      optimize = true;
    else if (!std::strcmp(argv[i], "--all-modes"))
      all_modes = true;
    else if (!std::strcmp(argv[i], "--bodies"))
      bodies = true;
    else {
      std::fprintf(stderr, "usage: %s [--geometry FILE] [--model FILE] [--optimize] [--all-modes] [--bodies]\n",
                   argv[0]);
      return 2;
    }
  }
  if (config_dir.empty() && (geometry_path == "/stage_geometry.yaml" || model_path == "/model.yaml")) {
    std::fprintf(stderr, "paper_tables: no config folder: set XYSTAGE_CONFIG_DIR, source a workspace that has "
                         "xystage_bringup, or give --geometry FILE and --model FILE\n");
    return 2;
  }
  try {
    // The node's loader on the files (no master): a refusal names the key and the file.
    const xystage_params::ParamTree tree = modelFiles(geometry_path, model_path).tree("");
    const Mechanism mech = loadMechanism(tree, "stage_geometry");
    const ModelConfig config = loadModelConfig(tree, "");
    const double min_fraction = config.design.limits.min_end_effector_energy_fraction;
    const StageModel model(mech, config.parameters);
    const int ee = mech.endEffector();
    const Matrix6d k = model.outputStiffness(ee);
    const HingeSection& s = config.parameters.section;
    std::printf(
        "xystage_model vs Lai, Gu & Zhu (2012); design l = %.2f mm, b = %.2f mm, t = %.3f mm; %zu bodies, %zu hinges\n",
        s.length * 1e3, s.width * 1e3, s.thickness * 1e3, mech.bodies().size(), mech.hinges().size());

    header("Table II: output stiffness of the end-effector (condensed, other bodies free)");
    row("x", 1.626, k(0, 0) * 1e-6, "N/um");
    row("y", 1.626, k(1, 1) * 1e-6, "N/um");
    row("z", 10.76, k(2, 2) * 1e-6, "N/um");
    row("theta_x", 39.22, k(3, 3) * 1e-3, "Nm/mrad");
    row("theta_y", 39.22, k(4, 4) * 1e-3, "Nm/mrad");
    row("theta_z", 8.62, k(5, 5) * 1e-3, "Nm/mrad");

    const std::vector<Mode> modes = model.modes();
    header("Table III: unloaded natural frequencies (stiffness-matrix column)");
    row("x", 417, modeFrequency(modes, Motion::kX, min_fraction), "Hz");
    row("y", 417, modeFrequency(modes, Motion::kY, min_fraction), "Hz");
    row("theta_z", 848, modeFrequency(modes, Motion::kThetaZ, min_fraction), "Hz");
    row("z", 982, modeFrequency(modes, Motion::kZ, min_fraction), "Hz");
    row("theta_x", 1604, modeFrequency(modes, Motion::kThetaX, min_fraction), "Hz");
    row("theta_y", 1604, modeFrequency(modes, Motion::kThetaY, min_fraction), "Hz");

    header("Table IV: loaded resonant frequency (analytical column), point payload on the end-effector");
    for (const double payload : {2.0, 5.0}) {
      ModelParameters p = config.parameters;
      p.payload_mass = payload;
      const StageModel loaded(mech, p);
      const double f = modeFrequency(loaded.modes(), Motion::kX, min_fraction);
      row(payload == 2.0 ? "x @ 2 kg" : "x @ 5 kg", payload == 2.0 ? 136 : 89, f, "Hz");
    }

    const InputOutputCompliance io = model.inputOutputCompliance();
    header("Eq. (35): end-effector motion per PZT force (F1 at body 2, F2 at body 6)");
    row("u_x / F_x", 6.06e-7, io.direct(0, 0), "m/N");
    row("u_y / F_y", 6.06e-7, io.direct(1, 1), "m/N");
    std::printf("  %-28s %12.3g %12.3g  %-10s (zero to round-off)\n", "u_y / F_x", -1.10e-38, io.direct(1, 0), "m/N");
    std::printf("  %-28s %12.3g %12.3g  %-10s (zero to round-off)\n", "u_x / F_y", -1.10e-38, io.direct(0, 1), "m/N");
    std::printf("  %-28s %12.3g %12.3g  %-10s (zero to round-off)\n", "theta_z / F_x", 1.10e-21, io.theta_z(0),
                "rad/N");
    std::printf("  %-28s %12.3g %12.3g  %-10s (zero to round-off)\n", "theta_z, F_x = F_y", 0.0,
                io.theta_z_per_equal_force, "rad/N");

    const DesignEvaluation ev = evaluateDesign(mech, config.parameters, config.design);
    header("Sec. IV: design checks at the design point");
    row("stress, one axis (K = 1)", 23e6, ev.single_axis_stress, "Pa");
    std::printf("  stress with both axes at full stroke (K = 1): %.4g Pa\n", ev.nominal_stress);
    row("workspace", 41e-6, ev.workspace, "m");
    row("max driving force", 70, ev.max_driving_force, "N");
    std::printf("  max stress (K = %.1f) %.3g Pa, allowable %.3g Pa; input stiffness %.4g N/um; frequency ratio %.3f\n",
                config.design.limits.stress_concentration_factor, ev.max_stress, ev.allowable_stress,
                ev.input_stiffness * 1e-6, ev.rotational_frequency / ev.translational_frequency);
    std::printf("  most stressed hinge: %s; largest hinge deflection %.4g m\n", ev.most_stressed_hinge.c_str(),
                ev.max_hinge_deflection);
    for (const ConstraintResult& c : ev.constraints) {
      std::printf("  constraint %-24s value %12.5g  limit %12.5g %-3s %s\n", c.name.c_str(), c.value, c.limit,
                  c.unit.c_str(), c.satisfied ? "ok" : "VIOLATED");
    }
    std::printf("  feasible: %s\n", ev.feasible ? "yes" : "no");

    if (bodies) {
      std::printf("\nBodies (mass, centre of mass, principal moments of inertia about it):\n");
      double total = 0.0;
      for (std::size_t i = 0; i < mech.bodies().size(); ++i) {
        const MassProperties& b = model.bodies()[i];
        total += b.mass;
        std::printf("  %2zu %-22s %7.1f g  at (%7.1f, %7.1f) mm  J = %.3g %.3g %.3g kg m^2\n", i + 1,
                    mech.bodies()[i].name.c_str(), b.mass * 1e3, b.center.x() * 1e3, b.center.y() * 1e3,
                    b.inertia(0, 0), b.inertia(1, 1), b.inertia(2, 2));
      }
      std::printf("  total %.1f g\n", total * 1e3);
    }

    if (all_modes) {
      std::printf("\nAll modes (frequency, end-effector dominant motion, end-effector kinetic-energy share):\n");
      for (std::size_t i = 0; i < modes.size() && i < 40; ++i) {
        std::printf("  %3zu %10.1f Hz  %-8s %.3f\n", i + 1, modes[i].frequency, motionName(modes[i].dominant_motion),
                    modes[i].end_effector_energy_fraction);
      }
    }

    if (optimize) {
      const OptimizationResult r = optimizeDesign(mech, config.parameters, config.design, config.optimizer);
      std::printf("\nOptimisation (%s), maximise the translational frequency:\n", r.algorithm.c_str());
      for (const OptimizationRun& run : r.runs) {
        std::printf("  start l=%.2f b=%.2f t=%.3f mm -> l=%.3f b=%.3f t=%.4f mm  f=%.2f Hz  %s%s  evals %d  active:",
                    run.start.length * 1e3, run.start.width * 1e3, run.start.thickness * 1e3, run.optimum.length * 1e3,
                    run.optimum.width * 1e3, run.optimum.thickness * 1e3, run.evaluation.translational_frequency,
                    run.status.c_str(), run.converged ? " (converged)" : " (NOT converged)", run.evaluations);
        for (const std::string& a : run.active_constraints) {
          std::printf(" %s", a.c_str());
        }
        std::printf("\n");
      }
      std::printf("  paper's design point: f = %.2f Hz\n", ev.translational_frequency);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "paper_tables: %s\n", e.what());
    return 1;
  }
  return 0;
}
