// Loading through the stack's parameter loader (config/*.yaml read without a master, as the node's namespace
// holds them): good files load; missing, wrong-typed and out-of-range entries are refused with the full key
// the user wrote and the file it came from; defaults are logged with their value.
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.h"

using namespace xystage_model;

namespace {
constexpr double kTol = 1e-12;
const std::string kNs = "/xystage/model";

XmlRpc::XmlRpcValue section(double l, double b, double t) {
  XmlRpc::XmlRpcValue v;
  v["hinge_length"] = l;
  v["hinge_width"] = b;
  v["hinge_thickness"] = t;
  return v;
}

/// The error of loading both files (after `edit`), "" when they load.
std::string errorOf(const std::function<void(xystage_params::YamlParams&)>& edit) {
  xystage_params::YamlParams p = test::paperFiles();
  edit(p);
  const xystage_params::ParamTree tree = p.tree(kNs);
  try {
    loadMechanism(tree, "stage_geometry");
    loadModelConfig(tree, "");
  } catch (const xystage_params::ParamError& e) {
    return e.what();
  }
  return "";
}

std::string model() {
  return test::configPath("model.yaml");
}
std::string geometry() {
  return test::configPath("stage_geometry.yaml");
}
}  // namespace

TEST(Config, repositoryFilesLoad) {
  const ModelConfig c = test::paperConfig();
  EXPECT_NEAR(c.parameters.section.length, 0.012, 1e-15);
  EXPECT_NEAR(c.parameters.material.youngs_modulus, 7.17e10, 1.0);
  EXPECT_EQ(c.parameters.shear, ShearTerms::kIncluded);
  EXPECT_EQ(c.optimizer.max_evaluations, 1500);
  EXPECT_EQ(c.optimizer.start_points.size(), 4u);
  EXPECT_NO_THROW(test::paperStage());
  EXPECT_EQ(errorOf([](auto&) {}), "");
}

TEST(Config, missingMaterialEntryIsNamedWithItsFullKeyAndFile) {
  EXPECT_EQ(errorOf([](auto& p) { p.erase("material/youngs_modulus"); }),
            kNs + "/material/youngs_modulus (" + model() + "): missing (required)");
}

TEST(Config, wrongTypedEntryIsNamed) {
  EXPECT_EQ(errorOf([](auto& p) { p.set("design/hinge_thickness", XmlRpc::XmlRpcValue("0.8 mm")); }),
            kNs + "/design/hinge_thickness (" + model() + "): must be a number, got a string '0.8 mm'");
  EXPECT_EQ(errorOf([](auto& p) { p.set("shear_terms", XmlRpc::XmlRpcValue("maybe")); }),
            kNs + "/shear_terms (" + model() + "): must be true or false, got a string 'maybe'");
}

TEST(Config, numberWrittenAsAYaml11StringIsANumber) {
  xystage_params::YamlParams p = test::paperFiles();
  p.set("material/youngs_modulus", XmlRpc::XmlRpcValue("7.17e10"));
  EXPECT_NEAR(loadModelConfig(p.tree(kNs), "").parameters.material.youngs_modulus, 7.17e10, 1.0);
}

TEST(Config, unknownBodyInAHingeIsNamedWithItsListPosition) {
  EXPECT_EQ(errorOf([](auto& p) { (*p.find("stage_geometry/hinges"))[3]["to"] = std::string("no_such_body"); }),
            kNs + "/stage_geometry/hinges[3]/to (" + geometry() +
                "): unknown body 'no_such_body' (one of bodies[]/name)");
}

TEST(Config, geometryRuleNamesTheKeysOfEveryFieldItRelates) {
  // A hinge from a body to itself: the Mechanism's rule, reported as both keys with their values.
  const std::string e = errorOf([](auto& p) {
    XmlRpc::XmlRpcValue& hinge = (*p.find("stage_geometry/hinges"))[4];
    hinge["from"] = static_cast<std::string>(hinge["to"]);
  });
  EXPECT_EQ(e.rfind(kNs + "/stage_geometry/hinges[4]/from (" + geometry() + ") = '", 0), 0u) << e;
  EXPECT_NE(e.find(", " + kNs + "/stage_geometry/hinges[4]/to (" + geometry() + ") = '"), std::string::npos) << e;
  EXPECT_NE(e.find(": a hinge cannot join a body to itself"), std::string::npos) << e;
}

TEST(Config, boxWithoutSizeIsNamedWithItsListPosition) {
  const std::string e = errorOf([](auto& p) {
    XmlRpc::XmlRpcValue& box = (*p.find("stage_geometry/bodies"))[0]["boxes"][0];
    box[2] = 0.0;
  });
  EXPECT_EQ(e.rfind(kNs + "/stage_geometry/bodies[0]/boxes[0] (" + geometry() + ") = [", 0), 0u) << e;
  EXPECT_NE(e.find("sizes must be > 0"), std::string::npos) << e;
}

TEST(Config, wrongTypedListIsNamed) {
  const std::string e = errorOf([](auto& p) { (*p.find("stage_geometry/bodies"))[0]["boxes"] = std::string("big"); });
  EXPECT_EQ(e, kNs + "/stage_geometry/bodies[0]/boxes (" + geometry() + "): must be a list, got a string 'big'");
}

TEST(Config, missingGeometryIsNamed) {
  EXPECT_EQ(errorOf([](auto& p) { p.erase("stage_geometry"); }),
            kNs + "/stage_geometry (" + model() + "): missing (load config/stage_geometry.yaml into the node's namespace)");
}

TEST(Config, nonPositiveThicknessIsRefusedByTheRuleNamingTheKey) {
  const std::string e = errorOf([](auto& p) { p.set("design/hinge_thickness", XmlRpc::XmlRpcValue(-8e-4)); });
  EXPECT_EQ(e.rfind(kNs + "/design/hinge_thickness (" + model() + ") = -0.0008: must be finite and > 0 m", 0), 0u) << e;
}

TEST(Config, designCheckRulesNameTheirKeys) {
  std::string e = errorOf([](auto& p) { p.set("design_checks/min_end_effector_energy_fraction", XmlRpc::XmlRpcValue(1.5)); });
  EXPECT_EQ(e, kNs + "/design_checks/min_end_effector_energy_fraction (" + model() + ") = 1.5: must lie in [0, 1]");
  e = errorOf([](auto& p) { p.set("design_checks/actuator/preload", XmlRpc::XmlRpcValue(-1.0)); });
  EXPECT_EQ(e, kNs + "/design_checks/actuator/preload (" + model() + ") = -1: must be finite and >= 0 N");
  // A cross-constraint names both keys, the one the user changed among them.
  e = errorOf([](auto& p) { p.set("design_checks/lower_bound/hinge_width", XmlRpc::XmlRpcValue(0.030)); });
  EXPECT_NE(e.find(kNs + "/design_checks/lower_bound/hinge_width (" + model() + ") = 0.03"), std::string::npos) << e;
  EXPECT_NE(e.find(kNs + "/design_checks/upper_bound/hinge_width ("), std::string::npos) << e;
}

TEST(Config, startPointRulesNameTheirKeys) {
  std::string e = errorOf([](auto& p) { (*p.find("optimization/start_points"))[2]["hinge_width"] = -0.02; });
  EXPECT_EQ(e.rfind(kNs + "/optimization/start_points[2]/hinge_width (" + model() + ") = -0.02: must be finite", 0), 0u)
      << e;
  e = errorOf([](auto& p) {
    XmlRpc::XmlRpcValue none;
    none.setSize(0);
    p.set("optimization/start_points", none);
  });
  EXPECT_EQ(e, kNs + "/optimization/start_points (" + model() + ") = []: needs at least one start point");
  e = errorOf([](auto& p) {
    XmlRpc::XmlRpcValue many;
    many.setSize(17);
    for (int i = 0; i < 17; ++i) many[i] = section(0.012, 0.020, 0.0008);
    p.set("optimization/start_points", many);
  });
  EXPECT_NE(e.find(kNs + "/optimization/start_points (" + model() + ")"), std::string::npos) << e;
  EXPECT_NE(e.find(": 17 given, at most 16"), std::string::npos) << e;
}

TEST(Config, timeBudgetIsOptionalAndItsDefaultIsLogged) {
  xystage_params::YamlParams p = test::paperFiles();
  EXPECT_NEAR(loadModelConfig(p.tree(kNs), "").optimizer.time_budget, 30.0, kTol);  // config/model.yaml
  p.set("optimization/time_budget", XmlRpc::XmlRpcValue(0.0));
  std::string e = errorOf([](auto& q) { q.set("optimization/time_budget", XmlRpc::XmlRpcValue(0.0)); });
  EXPECT_EQ(e, kNs + "/optimization/time_budget (" + model() + ") = 0: must be finite and > 0 s");
  p.erase("optimization/time_budget");
  std::vector<std::string> logged;
  const ModelConfig c = loadModelConfig(p.tree(kNs, [&](const std::string& l) { logged.push_back(l); }), "");
  EXPECT_NEAR(c.optimizer.time_budget, OptimizerConfig().time_budget, kTol);
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_EQ(logged[0], kNs + "/optimization/time_budget not set in " + model() + ": using the default 30");
}
