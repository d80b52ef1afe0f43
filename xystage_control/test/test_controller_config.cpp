// The ROS side of the gain table: the dynamic_reconfigure parameters generated from cfg/Gains.cfg are exactly
// the table's names (so the two definitions cannot drift apart), with the types the mapping expects, and a
// GainsConfig maps onto PidGains through the table; and the loader on the repository's own files (read with
// yaml-cpp into the tree rosparam would set, each with its config_file): accepted, and a broken key refused
// naming the full key and its file. No ROS master needed.
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "controller_config.h"
#include "xystage_control/control/gain_table.h"
#include "xystage_control/testing/paper_experiments.h"

namespace xystage_control {
namespace {

constexpr double kExact = 1e-12;

TEST(GainsConfig, ListsExactlyTheNamesOfTheGainTable) {
  std::map<std::string, std::string> generated;  // name -> type
  for (const auto& p : GainsConfig::__getParamDescriptions__()) generated[p->name] = p->type;
  std::set<std::string> from_table;
  for (const char* axis : {"x", "y"}) {
    for (const GainField& f : gainTable()) {
      const std::string name = reconfigureName(axis, f);
      from_table.insert(name);
      const auto it = generated.find(name);
      if (it == generated.end()) {
        ADD_FAILURE() << "cfg/Gains.cfg lacks " << name;
        continue;
      }
      EXPECT_EQ(it->second, f.kind == GainField::Kind::kAntiWindup ? "int" : "double") << name;
    }
  }
  for (const auto& [name, type] : generated) {
    EXPECT_EQ(from_table.count(name), 1u)
        << "cfg/Gains.cfg has " << name << " (" << type << "), the gain table does not";
  }
  EXPECT_EQ(generated.size(), 2 * kGainFieldCount);
}

TEST(GainsConfig, MapsOntoPidGainsThroughTheTableKeepingTheLimits) {
  GainsConfig c = GainsConfig::__getDefault__();
  c.y_kp = 2.5e6;
  c.y_ki = 4.0e8;
  c.y_anti_windup = 0;
  c.y_notch2_frequency = 340.0;
  c.x_kp = 1.0;  // the other axis must not leak in
  PidGains base;
  base.output_min = -1.0;
  base.output_max = 9.0;
  const PidGains g = gainsFromReconfigure(c, 1, base);
  EXPECT_NEAR(g.kp, 2.5e6, kExact);
  EXPECT_NEAR(g.ki, 4.0e8, kExact);
  EXPECT_EQ(g.anti_windup, AntiWindup::kBackCalculation);
  EXPECT_NEAR(g.notches[1].frequency, 340.0, kExact);
  EXPECT_NEAR(g.notches[1].width, 50.0, kExact) << "Gains.cfg's default width";
  EXPECT_NEAR(g.output_min, -1.0, kExact);
  EXPECT_NEAR(g.output_max, 9.0, kExact);
}

// YAML roughly as rosparam sets it: scalars as bool, int, double or string (yaml-cpp reads 3.206e4 as a
// double where PyYAML gives a string; the loader accepts both).
XmlRpc::XmlRpcValue toXmlRpc(const YAML::Node& n) {
  XmlRpc::XmlRpcValue v;
  if (n.IsMap()) {
    v.begin();
    for (const auto& kv : n) v[kv.first.as<std::string>()] = toXmlRpc(kv.second);
  } else if (n.IsSequence()) {
    v.setSize(static_cast<int>(n.size()));
    for (std::size_t i = 0; i < n.size(); ++i) v[static_cast<int>(i)] = toXmlRpc(n[i]);
  } else {
    const std::string text = n.as<std::string>();
    int i = 0;
    double d = 0.0;
    if (text == "true" || text == "false") {
      v = text == "true";
    } else if (YAML::convert<int>::decode(n, i) && text.find_first_of(".eE") == std::string::npos) {
      v = i;
    } else if (YAML::convert<double>::decode(n, d)) {
      v = d;
    } else {
      v = text;
    }
  }
  return v;
}

XmlRpc::XmlRpcValue load(const std::string& name) {
  XmlRpc::XmlRpcValue v = toXmlRpc(YAML::LoadFile(std::string(XYSTAGE_CONFIG_DIR) + "/" + name));
  return v;
}

/// /xystage with plant.yaml, stage.yaml and controller.yaml (in controller/) as controller.launch loads them.
XmlRpc::XmlRpcValue repositoryTree() {
  XmlRpc::XmlRpcValue root;
  root.begin();
  root["nominal_plant"] = load("plant.yaml")["nominal_plant"];
  root["nominal_plant"]["config_file"] = "config/plant.yaml";
  root["stage"] = load("stage.yaml")["stage"];
  root["stage"]["config_file"] = "config/stage.yaml";
  root["controller"] = load("controller.yaml");
  root["controller"]["config_file"] = "config/controller.yaml";
  return root;
}

std::string refusal(XmlRpc::XmlRpcValue root) {
  const xystage_params::ParamTree tree(root, "/xystage");
  try {
    loadControllerConfig(tree, "controller");
  } catch (const xystage_params::ParamError& e) {
    return e.what();
  }
  return "";
}

TEST(ControllerParameters, RepositoryFilesAreAcceptedWithTheDerivedGainsAndDefaultsLogged) {
  std::vector<std::string> logged;
  XmlRpc::XmlRpcValue root = repositoryTree();
  const xystage_params::ParamTree tree(root, "/xystage", [&](const std::string& line) { logged.push_back(line); });
  const ControllerConfig c = loadControllerConfig(tree, "controller");
  EXPECT_NEAR(c.sample_period, 5e-5, kExact);
  EXPECT_EQ(c.loop_name, "/xystage/driver");
  EXPECT_GT(c.gains[0].gains.kp, 0.0) << "kp derived by the gain design (not in controller.yaml)";
  ASSERT_EQ(c.notes.size(), 2u);
  bool kp_logged = false;
  for (const std::string& l : logged) kp_logged |= l.find("/xystage/controller/x/kp") != std::string::npos;
  EXPECT_TRUE(kp_logged) << "the derived kp is logged as a default with its value";
}

TEST(ControllerParameters, RefusalsNameTheFullKeyAndItsFile) {
  XmlRpc::XmlRpcValue r = repositoryTree();
  r["controller"]["trajectory"]["max_frequency"] = -1.0;
  std::string why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/trajectory/max_frequency (config/controller.yaml) = -1"), std::string::npos)
      << why;

  r = repositoryTree();
  r["controller"]["gain_design"]["crossover_frequency"] = 20000.0;
  why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/gain_design/crossover_frequency (config/controller.yaml)"), std::string::npos)
      << why;
  EXPECT_NE(why.find("/xystage/nominal_plant/sample_period (config/plant.yaml)"), std::string::npos) << why;

  r = repositoryTree();
  r["controller"]["y"]["notch1"]["frequency"] = 340.0;
  r["controller"]["y"]["notch1"]["depth"] = 1.5;
  why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/y/notch1/depth (config/controller.yaml) = 1.5: must be in [0, 1)"),
            std::string::npos)
      << why;

  r = repositoryTree();
  r["controller"]["x"]["anti_windup"] = "sometimes";
  why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/x/anti_windup (config/controller.yaml)"), std::string::npos) << why;

  r = repositoryTree();
  r["controller"]["trajectory"]["max_following_error"] = -1e-6;
  why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/trajectory/max_following_error (config/controller.yaml)"), std::string::npos)
      << why;

  // An unstable nominal plant: (s + 4)(s - 1), a pole at +1 rad/s.
  r = repositoryTree();
  XmlRpc::XmlRpcValue den;
  den.setSize(3);
  den[0] = 1.0, den[1] = 3.0, den[2] = -4.0;
  XmlRpc::XmlRpcValue num;
  num.setSize(1);
  num[0] = 1e-6;
  r["nominal_plant"]["x"]["numerator"] = num;
  r["nominal_plant"]["x"]["denominator"] = den;
  why = refusal(r);
  EXPECT_NE(why.find("/xystage/nominal_plant/x/denominator (config/plant.yaml)"), std::string::npos) << why;
  EXPECT_NE(why.find("pole at s = 1 "), std::string::npos) << why;
}

TEST(ControllerParameters, LearningSectionIsReadAndItsRefusalsNameTheKey) {
  XmlRpc::XmlRpcValue r = repositoryTree();
  {
    const xystage_params::ParamTree tree(r, "/xystage");
    ::setenv("ROS_HOME", "/tmp/xystage_test_ros_home", 1);
    const ControllerConfig c = loadControllerConfig(tree, "controller");
    EXPECT_NEAR(c.learning.learning_gain, 0.5, kExact);
    EXPECT_EQ(c.learning.max_passes, 20);
    EXPECT_EQ(c.learning_directory, "/tmp/xystage_test_ros_home/xystage/learned") << "'' in the file: under ROS_HOME";
    ASSERT_EQ(c.plants.size(), 2u);
    EXPECT_NEAR(c.plants[0].dcGain(), c.builder->inverse(0).dcGain(), 1e-6 * c.plants[0].dcGain())
        << "the plants learning uses are the ones the feedforward inverts";
  }
  r["controller"]["learning"]["directory"] = "/data/learned";
  {
    const xystage_params::ParamTree tree(r, "/xystage");
    EXPECT_EQ(loadControllerConfig(tree, "controller").learning_directory, "/data/learned");
  }
  for (const double gain : {0.0, 1.5}) {
    r = repositoryTree();
    r["controller"]["learning"]["learning_gain"] = gain;
    const std::string why = refusal(r);
    EXPECT_NE(why.find("/xystage/controller/learning/learning_gain (config/controller.yaml) = "), std::string::npos)
        << why;
    EXPECT_NE(why.find("(0, 1]"), std::string::npos) << why;
  }
  r = repositoryTree();
  r["controller"]["learning"]["max_passes"] = 0;
  std::string why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/learning/max_passes (config/controller.yaml) = 0: must be >= 1"),
            std::string::npos)
      << why;
  r = repositoryTree();
  r["controller"]["learning"]["q_bandwidth"] = "fast";
  why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/learning/q_bandwidth (config/controller.yaml)"), std::string::npos) << why;
}

// Numbers the READMEs quote: the controller computes them from the repository's files, so a change of plant,
// range or experiment that moves them fails here until the text says the new value.
std::string readFile(const std::string& relative) {
  std::ifstream in(std::string(XYSTAGE_SOURCE_ROOT) + "/" + relative);
  EXPECT_TRUE(in.good()) << relative;
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string formatted(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

TEST(DocumentedNumbers, ReachableRangeIsTheDcGainTimesTheVoltageRange) {
  XmlRpc::XmlRpcValue root = repositoryTree();
  const ControllerConfig c = loadControllerConfig(xystage_params::ParamTree(root, "/xystage"), "controller");
  const std::string readme = readFile("README.md");
  for (int a = 0; a < 2; ++a) {
    const double reach = c.builder->inverse(a).dcGain() * c.builder->settings().voltage_max[a];
    const std::string um = formatted("%.2f um", reach * 1e6);
    EXPECT_NE(readme.find(um), std::string::npos) << "README.md should quote the reachable range " << um;
  }
}

TEST(DocumentedNumbers, RefusedCirclesQuoteTheVoltagesTheControllerNames) {
  XmlRpc::XmlRpcValue root = repositoryTree();
  const ControllerConfig c = loadControllerConfig(xystage_params::ParamTree(root, "/xystage"), "controller");
  const ExperimentTable table = ExperimentTable::load(defaultExperimentsFile());
  const std::string readme = readFile("README.md"), control_readme = readFile("xystage_control/README.md");
  for (const char* label : {"fig26_circle_251um_s", "fig26_circle_502um_s"}) {
    const TrajectoryRequest& request = table.at(label).request;
    std::string why;
    EXPECT_EQ(c.builder->build(request, request.offset, &why), nullptr) << label << " is expected to be refused";
    const std::size_t needs = why.find("needs "), end = why.find(" at the amplifier input");
    ASSERT_NE(needs, std::string::npos) << why;
    ASSERT_NE(end, std::string::npos) << why;
    const std::string range = why.substr(needs, end - needs);  // "needs -0.958 V .. 11 V"
    EXPECT_NE(readme.find(range), std::string::npos) << "README.md should quote \"" << range << "\" for " << label;
    EXPECT_NE(control_readme.find(range), std::string::npos)
        << "xystage_control/README.md should quote \"" << range << "\" for " << label;
  }
}

TEST(ControllerParameters, StartupGainsWithoutMarginAreRefusedNamingTheKeysUnlessAllowed) {
  // Given controller.yaml with X kp 1e9 V/m, ki 1e12 V/(m s) (the loop swings 0 <-> 10 V), When the
  // controller loads it, Then it refuses naming both keys, the margins and the override; with
  // allow_unstable_gains true it starts.
  XmlRpc::XmlRpcValue r = repositoryTree();
  r["controller"]["x"]["kp"] = 1.0e9;
  r["controller"]["x"]["ki"] = 1.0e12;
  std::string why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/x/kp (config/controller.yaml) = "), std::string::npos) << why;
  EXPECT_NE(why.find("/xystage/controller/x/ki (config/controller.yaml) = "), std::string::npos) << why;
  EXPECT_NE(why.find("phase margin 5.9 deg"), std::string::npos) << why;  // 1.2 dB of gain margin: chatter
  EXPECT_NE(why.find("gain margin"), std::string::npos) << why;
  EXPECT_NE(why.find("/xystage/controller/allow_unstable_gains"), std::string::npos) << why;
  EXPECT_EQ(why.find("/xystage/controller/y/"), std::string::npos) << "only the axis that fails is named: " << why;

  r["controller"]["allow_unstable_gains"] = true;
  const xystage_params::ParamTree tree(r, "/xystage");
  const ControllerConfig c = loadControllerConfig(tree, "controller");
  EXPECT_TRUE(c.allow_unstable_gains);
  EXPECT_NEAR(c.gains[0].gains.kp, 1.0e9, kExact);

  // Y kp 13 x the derived 9.14e5 V/m: 22 dB of its 27.3 dB gain margin used up, below the 6 dB floor.
  r = repositoryTree();
  r["controller"]["y"]["kp"] = 1.2e7;
  why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/y/kp (config/controller.yaml) = "), std::string::npos) << why;
  EXPECT_NE(why.find("margin"), std::string::npos) << why;
}

}  // namespace
TEST(ControllerParameters, HysteresisFileTurnsCompensationOnOrIsRefusedNamingTheKey) {
  const std::string good = ::testing::TempDir() + "hysteresis_good.yaml";
  const std::string bad = ::testing::TempDir() + "hysteresis_bad.yaml";
  const std::string body = "    offset: 0.0\n    input_min: 0.0\n    input_max: 10.0\n    thresholds: [0.5, 1.5]\n";
  std::ofstream(good) << "hysteresis:\n  x:\n    gain: 0.6\n" << body << "    weights: [0.1, 0.05]\n";
  std::ofstream(bad) << "hysteresis:\n  x:\n    gain: 0.6\n" << body << "    weights: [0.1, -0.05]\n";

  XmlRpc::XmlRpcValue r = repositoryTree();
  EXPECT_FALSE(loadControllerConfig(xystage_params::ParamTree(r, "/xystage"), "controller").builder->hysteresis(0))
      << "the repository's controller.yaml leaves it off";
  r["controller"]["feedforward"]["hysteresis_file"] = good;
  const ControllerConfig c = loadControllerConfig(xystage_params::ParamTree(r, "/xystage"), "controller");
  ASSERT_TRUE(c.builder->hysteresis(0).has_value());
  EXPECT_NEAR(c.builder->hysteresis(0)->weights[1], 0.05, kExact);
  EXPECT_FALSE(c.builder->hysteresis(1).has_value()) << "the file names x only";
  EXPECT_EQ(c.builder->hysteresisPath(), HysteresisPath::kFeedforward) << "the repository's default";
  r["controller"]["feedforward"]["hysteresis_path"] = "whole_command";
  EXPECT_EQ(loadControllerConfig(xystage_params::ParamTree(r, "/xystage"), "controller").builder->hysteresisPath(),
            HysteresisPath::kWholeCommand);
  r["controller"]["feedforward"]["hysteresis_path"] = "feedback";
  std::string path_why = refusal(r);
  EXPECT_NE(path_why.find("/xystage/controller/feedforward/hysteresis_path"), std::string::npos) << path_why;
  EXPECT_NE(path_why.find("must be 'feedforward' or 'whole_command', not 'feedback'"), std::string::npos) << path_why;
  r["controller"]["feedforward"]["hysteresis_path"] = "feedforward";

  r["controller"]["feedforward"]["hysteresis_file"] = bad;
  std::string why = refusal(r);
  EXPECT_NE(why.find("/xystage/controller/feedforward/hysteresis_file (config/controller.yaml)"), std::string::npos)
      << why;
  EXPECT_NE(why.find("hysteresis/x/weights[1]"), std::string::npos) << why;
  r["controller"]["feedforward"]["hysteresis_file"] = "config/hysteresis.yaml";
  why = refusal(r);
  EXPECT_NE(why.find("must be an absolute path"), std::string::npos) << why;

  // The model is in effective volts of the plant it was fitted against: a file fitted against another G(0) is
  // refused (1 % tolerance), one that records the controller's own G(0) (config/plant.yaml, 3.715e-6 m/V) is taken.
  const std::string same = ::testing::TempDir() + "hysteresis_same_plant.yaml";
  const std::string other = ::testing::TempDir() + "hysteresis_other_plant.yaml";
  std::ofstream(same) << "hysteresis:\n  x:\n    gain: 0.6\n" << body << "    weights: [0.1, 0.05]\n"
                      << "    plant_dc_gain: 3.7155e-6\n";
  std::ofstream(other) << "hysteresis:\n  x:\n    gain: 0.6\n" << body << "    weights: [0.1, 0.05]\n"
                       << "    plant_dc_gain: 3.9e-6\n";
  r["controller"]["feedforward"]["hysteresis_file"] = same;
  EXPECT_TRUE(loadControllerConfig(xystage_params::ParamTree(r, "/xystage"), "controller").builder->hysteresis(0));
  r["controller"]["feedforward"]["hysteresis_file"] = other;
  why = refusal(r);
  EXPECT_NE(why.find("fitted against a plant of G(0) 3.9e-06 m/V, the controller's plant has 3.715e-06 m/V (5.0 % "
                     "apart"),
            std::string::npos)
      << why;
  EXPECT_NE(why.find("identify the hysteresis again"), std::string::npos) << why;
}


TEST(ControllerParameters, HomeIsReadAndMustBeReachableWithoutARail) {
  // Given the shipped controller.yaml, Then home is (18, 18) um and approached at start-up; When it sits on a rail or
  // beyond the reachable range, Then the refusal names the key, its file and the range.
  XmlRpc::XmlRpcValue r = repositoryTree();
  {
    const ControllerConfig c = loadControllerConfig(xystage_params::ParamTree(r, "/xystage"), "controller");
    EXPECT_NEAR(c.home.position[0], 18e-6, kExact);
    EXPECT_NEAR(c.home.position[1], 18e-6, kExact);
    EXPECT_TRUE(c.home.at_start);
    const TrajectoryRequest h = homeRequest(c.home);
    EXPECT_EQ(h.type, static_cast<int>(Shape::kStep));
    EXPECT_EQ(h.axes, kAxisMaskX | kAxisMaskY);
    std::string why;
    EXPECT_NE(c.builder->build(h, {0.0, 0.0}, &why), nullptr) << "home is reachable from the 0 V start: " << why;
  }
  for (const double bad : {0.0, 36.7e-6, -1e-6}) {
    XmlRpc::XmlRpcValue b = repositoryTree();
    b["controller"]["home"]["position"][1] = bad;
    const std::string why = refusal(b);
    EXPECT_NE(why.find("/xystage/controller/home/position (config/controller.yaml)"), std::string::npos) << why;
    EXPECT_NE(why.find("y = "), std::string::npos) << why;
    EXPECT_NE(why.find("outside the reachable range 0 .. 36.64 um"), std::string::npos) << why;
  }
  r["controller"]["home"]["at_start"] = false;
  EXPECT_FALSE(loadControllerConfig(xystage_params::ParamTree(r, "/xystage"), "controller").home.at_start);
}

}  // namespace xystage_control
