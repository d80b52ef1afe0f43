// YAML loading: good files load, missing and wrong-typed entries are named in the error.
#include <functional>

#include <gtest/gtest.h>

#include "test_util.h"

using namespace xystage_model;

namespace {
std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, repositoryFilesLoad) {
  const ModelConfig c = test::paperConfig();
  EXPECT_NEAR(c.parameters.section.length, 0.012, 1e-15);
  EXPECT_NEAR(c.parameters.material.youngs_modulus, 7.17e10, 1.0);
  EXPECT_EQ(c.parameters.shear, ShearTerms::kIncluded);
  EXPECT_NO_THROW(test::paperStage());
}

TEST(Config, missingMaterialEntryIsNamed) {
  YAML::Node root = loadYamlFile(test::configPath("model.yaml"));
  root["material"].remove("youngs_modulus");
  EXPECT_EQ(errorOf([&] { loadModelConfig(root, "/xystage/model"); }),
            "/xystage/model/material/youngs_modulus: missing");
}

TEST(Config, wrongTypedEntryIsNamed) {
  YAML::Node root = loadYamlFile(test::configPath("model.yaml"));
  root["design"]["hinge_thickness"] = "thin";
  EXPECT_NE(errorOf([&] { loadModelConfig(root, "m"); }).find("m/design/hinge_thickness: expected"), std::string::npos);
  YAML::Node quoted = YAML::Load("{a: \"0.5\"}");
  root = loadYamlFile(test::configPath("model.yaml"));
  root["material"]["poisson_ratio"] = quoted["a"];
  EXPECT_NE(errorOf([&] { loadModelConfig(root, "m"); }).find("m/material/poisson_ratio: expected a number"),
            std::string::npos);
}

TEST(Config, unknownBodyInAHingeIsNamed) {
  YAML::Node geometry = loadYamlFile(test::configPath("stage_geometry.yaml"))["stage_geometry"];
  geometry["hinges"][3]["to"] = "no_such_body";
  EXPECT_NE(errorOf([&] { loadMechanism(geometry, "g"); }).find("g/hinges[3]/to: unknown body 'no_such_body'"),
            std::string::npos);
}

TEST(Config, nonPositiveThicknessIsRejected) {
  YAML::Node root = loadYamlFile(test::configPath("model.yaml"));
  root["design"]["hinge_thickness"] = -0.0008;
  EXPECT_EQ(errorOf([&] { loadModelConfig(root, "m"); }), "m/design/hinge_thickness: must be > 0");
}

TEST(Config, timeBudgetIsReadAndANonPositiveOneIsNamed) {
  YAML::Node root = loadYamlFile(test::configPath("model.yaml"));
  EXPECT_NEAR(loadModelConfig(root, "m").optimizer.time_budget, 30.0, 1e-12);  // config/model.yaml
  root["optimization"]["time_budget"] = 0.0;
  EXPECT_EQ(errorOf([&] { loadModelConfig(root, "m"); }), "m/optimization/time_budget: must be > 0");
  root["optimization"].remove("time_budget");
  EXPECT_NEAR(loadModelConfig(root, "m").optimizer.time_budget, OptimizerConfig().time_budget, 1e-12);
}

TEST(Config, moreThan16StartPointsAreNamed) {
  YAML::Node root = loadYamlFile(test::configPath("model.yaml"));
  const YAML::Node first = YAML::Clone(root["optimization"]["start_points"][0]);
  while (root["optimization"]["start_points"].size() <= kMaxStartPoints) {
    root["optimization"]["start_points"].push_back(YAML::Clone(first));
  }
  EXPECT_EQ(errorOf([&] { loadModelConfig(root, "m"); }), "m/optimization/start_points: at most 16 start points");
}
