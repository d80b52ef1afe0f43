// Tier-1/2 tests of the identification's files: the run files round-trip and are refused with the key named; the
// plant.yaml xystage_identify_fit writes is read UNCHANGED by the project's loaders (the simulator's through
// loadDriverConfig, the controller's through loadControllerConfig, from YAML files as the launch files load them),
// and so is the controller YAML xystage_tune writes.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "controller_config.h"
#include "xystage_control/identification/plant_report.h"
#include "xystage_control/identification/run_files.h"
#include "xystage_control/testing/simulated_run.h"
#include "xystage_control/identification/tuning.h"
#include "xystage_driver/ros_params.h"
#include "xystage_params/yaml_params.h"

using namespace xystage_control::identification;

namespace {
const std::string kConfig = XYSTAGE_CONFIG_DIR;
constexpr double kRelTol = 1e-8;  // coefficients written with 10 significant digits

std::string tempPath(const std::string& name) {
  return (testing::TempDir().empty() ? std::string("/tmp/") : testing::TempDir()) + "identfiles_" + name;
}

ExcitationSpec shortSpec() {
  ExcitationSpec s;
  s.amplitude = 0.5;
  s.f_min = 4.0;
  s.f_max = 2000.0;
  s.period = 0.25;
  s.periods = 5;
  s.transient_periods = 4;  // 1 s: Gxx's 77 ms pole settled (less leaves a transient that the fit refuses)
  s.lines_per_decade = 10;
  return s;
}

/// An identified plant from two short simulated runs (mismatch seed 2).
IdentifiedPlant identified() {
  xystage_driver::SimulatorConfig c = xystage_driver::SimulatorConfig::ideal();
  c.seed = 2;
  c.mismatch.enabled = true;
  c.cross_coupling.enabled = true;
  c.initial_voltage = {5.0, 5.0};
  xystage_driver::SimulatedStage stage(c);
  const RunResponse x = estimateRun(simulateOpenLoopRun(stage, shortSpec(), 0, {5.0, 5.0}));
  const RunResponse y = estimateRun(simulateOpenLoopRun(stage, shortSpec(), 1, {5.0, 5.0}));
  return identifyPlant(x, y, FitOptions{}, readNominalPlant(kConfig + "/plant.yaml"));
}

std::string refusal(const std::string& yaml_text, const std::string& csv_text) {
  const std::string stem = tempPath("bad");
  std::ofstream(stem + ".yaml") << yaml_text;
  std::ofstream(stem + ".csv") << csv_text;
  try {
    readRunFiles(stem + ".yaml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

const char* const kGoodYaml =
    "excited_axis: x\nloop: open\namplitude: 0.5\nbias: [5.0, 5.0]\nexcitation:\n  kind: square\n"
    "  sample_period: 5.0e-5\n  amplitude: 0.5\n  f_min: 1.0\n  f_max: 2000.0\n  period: 0.001\n  periods: 2\n"
    "  transient_periods: 1\n  crest_factor: 0.0\n  seed: 1\n";
}  // namespace

TEST(RunFiles, RoundTripEverySampleAndTheSpec) {
  xystage_driver::SimulatedStage stage(xystage_driver::SimulatorConfig::ideal());
  ExcitationSpec s = shortSpec();
  s.kind = ExcitationKind::kPrbs;
  s.seed = 7;
  const RunRecord run = simulateOpenLoopRun(stage, s, 1, {4.0, 6.0});
  writeRunFiles(run, tempPath("rt"));
  const RunRecord back = readRunFiles(tempPath("rt") + ".yaml");
  EXPECT_EQ(back.excited_axis, 1);
  EXPECT_FALSE(back.closed_loop);
  EXPECT_EQ(back.excitation.kind, ExcitationKind::kPrbs);
  EXPECT_EQ(back.excitation.seed, 7u);
  EXPECT_NEAR(back.bias[1], 6.0, 1e-15);
  ASSERT_EQ(back.u[1].size(), run.u[1].size());
  for (std::size_t k = 0; k < run.u[1].size(); ++k) {
    ASSERT_EQ(back.u[1][k], run.u[1][k]) << k;  // %.17g: exact
    ASSERT_EQ(back.y[0][k], run.y[0][k]) << k;
  }
}

TEST(RunFiles, BadEntriesAreRefusedNamingTheFileAndKey) {
  const std::string csv = "index,u_x,u_y,y_x,y_y\n";
  std::string rows;
  for (int k = 0; k < 40; ++k) rows += std::to_string(k) + ",5.5,5,1e-6,2e-6\n";
  EXPECT_EQ(refusal(kGoodYaml, csv + rows), "");
  std::string y = kGoodYaml;
  y.replace(y.find("f_max: 2000.0"), 13, "f_max: 12000.0");
  EXPECT_NE(refusal(y, csv + rows).find("identfiles_bad.yaml: excitation/f_max, excitation/sample_period:"),
            std::string::npos)
      << refusal(y, csv + rows);
  y = kGoodYaml;
  y.replace(y.find("kind: square"), 12, "kind: chirp");
  EXPECT_NE(refusal(y, csv + rows).find("excitation/kind: must be square"), std::string::npos);
  y = kGoodYaml;
  y.replace(y.find("excited_axis: x"), 15, "excited_axis: z");
  EXPECT_NE(refusal(y, csv + rows).find("excited_axis: must be x or y"), std::string::npos);
  std::string gap = rows;
  gap.replace(gap.find("\n7,"), 3, "\n8,");
  EXPECT_NE(refusal(kGoodYaml, csv + gap).find("identfiles_bad.csv:9: index 8 where 7 was expected"), std::string::npos)
      << refusal(kGoodYaml, csv + gap);
  EXPECT_NE(refusal(kGoodYaml, "index,u_x,y_x\n").find("header must begin with index,u_x,u_y,y_x,y_y"),
            std::string::npos);
}

TEST(IdentifiedPlantFile, IsReadUnchangedByTheSimulatorAndControllerLoaders) {
  // Given the plant.yaml written from an identification, When the driver's and the controller's loaders read it
  // in place of config/plant.yaml (with the repository's other files), Then both accept it and hold the fit.
  const IdentifiedPlant p = identified();
  const std::string path = tempPath("plant.yaml");
  writeText(path, plantYaml(p));
  xystage_params::YamlParams y;
  y.load(path, "", "nominal_plant");
  y.load(kConfig + "/stage.yaml", "", "stage");
  y.load(kConfig + "/driver.yaml", "driver");
  y.load(kConfig + "/simulator.yaml", "driver/simulator");
  y.load(kConfig + "/controller.yaml", "controller");
  const xystage_params::ParamTree tree = y.tree("/xystage");
  const xystage_driver::DriverConfig driver = xystage_driver::loadDriverConfig(tree, "driver");
  for (int a = 0; a < 2; ++a) {
    const std::vector<double>& den = driver.simulator.nominal[a].denominator();
    const std::vector<double>& fit = p.direct[a].model.denominator();
    ASSERT_EQ(den.size(), fit.size());
    for (std::size_t i = 0; i < den.size(); ++i) EXPECT_NEAR(den[i], fit[i], kRelTol * std::abs(fit[i])) << a << i;
    EXPECT_NEAR(driver.simulator.nominal[a].dcGain(), p.direct[a].model.dcGain(), kRelTol * p.direct[a].model.dcGain());
  }
  EXPECT_NEAR(driver.simulator.cross_coupling.yx_db, p.yx_db, 1e-3);
  EXPECT_NEAR(driver.simulator.cross_coupling.xy_db, p.xy_db, 1e-3);
  const xystage_control::ControllerConfig c = xystage_control::loadControllerConfig(tree, "controller");
  EXPECT_NEAR(c.builder->inverse(0).dcGain(), p.direct[0].model.dcGain(), 1e-6 * p.direct[0].model.dcGain());
}

TEST(TunedControllerFile, IsAcceptedByTheControllerLoaderWithTheTunedGains) {
  const IdentifiedPlant p = identified();
  const std::string plant = tempPath("plant2.yaml"), controller = tempPath("controller.yaml");
  writeText(plant, plantYaml(p));
  TuneOptions o;
  o.design.crossover_frequency = 80.0;
  o.design.phase_margin = 60.0;
  const std::array<AxisTuning, 2> t = tunePlant({p.direct[0].model, p.direct[1].model}, p.sample_period, o);
  EXPECT_NEAR(t[0].margins.crossover_frequency, 80.0, 0.5);
  EXPECT_NEAR(t[0].margins.phase_margin, 60.0, 0.5);
  writeText(controller, controllerYaml(t, o, kConfig + "/controller.yaml", plant));
  xystage_params::YamlParams y;
  y.load(plant, "", "nominal_plant");
  y.load(kConfig + "/stage.yaml", "", "stage");
  y.load(controller, "controller");
  const xystage_control::ControllerConfig c = xystage_control::loadControllerConfig(y.tree("/xystage"), "controller");
  for (int a = 0; a < 2; ++a) {
    EXPECT_NEAR(c.gains[a].gains.kp, t[a].gains.kp, 1e-6 * t[a].gains.kp) << a;
    EXPECT_NEAR(c.gains[a].gains.ki, t[a].gains.ki, 1e-6 * t[a].gains.ki) << a;
  }
}
