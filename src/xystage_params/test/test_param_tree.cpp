// The loader without a master: a parameter tree built in the test, read into a small config struct whose
// validate() throws ConfigError. Checks the number-string rule, type errors, defaults being logged with
// their value, and that a broken rule comes back naming the user's key, its value and its file.
#include <array>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_params/param_tree.h"

using namespace xystage_params;

namespace {
constexpr double kTol = 1e-12;

// A config struct in the shape the packages use: a rule per field plus one cross-constraint.
struct Demo {
  double period = 5e-5;  // s
  double margin = 3e-5;  // s, must stay below period
  int priority = 80;
  bool enabled = true;
  std::array<double, 2> range{0.0, 10.0};
  std::vector<double> coefficients;
  void validate() const {
    require(period > 0.0, "period", "must be > 0 s");
    require(priority >= 1 && priority <= 99, "rt.priority", "must be in 1..99");
    requireRelated(margin >= 0.0 && margin < period, {"margin", "period"}, "margin must be in [0, period) s");
    for (int a = 0; a < 2; ++a) require(range[a] >= 0.0, element("range", a), "must be >= 0 V");
  }
};

XmlRpc::XmlRpcValue list(std::vector<XmlRpc::XmlRpcValue> items) {
  XmlRpc::XmlRpcValue v;
  v.setSize(static_cast<int>(items.size()));
  for (std::size_t i = 0; i < items.size(); ++i) v[static_cast<int>(i)] = items[i];
  return v;
}

// A copy of the struct `v` without `key` (this xmlrpcpp has no deleteMember).
XmlRpc::XmlRpcValue without(XmlRpc::XmlRpcValue v, const std::string& key) {
  XmlRpc::XmlRpcValue out;
  out.begin();  // an empty struct
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (it->first != key) out[it->first] = it->second;
  }
  return out;
}

// /stage/node with the keys of Demo, loaded from "node.yaml"; `period` overridden by a launch argument.
XmlRpc::XmlRpcValue shippedTree() {
  XmlRpc::XmlRpcValue root;
  XmlRpc::XmlRpcValue& node = root["node"];
  node["config_file"] = std::string("config/node.yaml");
  node["sample_period"] = 5e-5;
  node["realtime"]["margin"] = std::string("3.0e-5");  // written 3.0e-5: a number for us
  node["realtime"]["priority"] = 80;
  node["enabled"] = true;
  node["range"] = list({0.0, 10});
  node["numerator"] = list({8.01e-6, std::string("4.794e4"), 1});
  return root;
}

struct Loaded {
  Demo demo;
  Bindings bindings;
  std::vector<std::string> log;
};

void load(const ParamTree& tree, Loaded& l) {
  const Section s = tree.section("node", &l.bindings);
  s.get("sample_period", l.demo.period, "period");
  s.get("realtime/margin", l.demo.margin, "margin");
  s.child("realtime", "rt.").get("priority", l.demo.priority);
  s.optional("enabled", l.demo.enabled);
  s.get("range", l.demo.range);
  s.get("numerator", l.demo.coefficients, "coefficients");
  tree.validate(l.demo, l.bindings);
}

std::string errorOf(XmlRpc::XmlRpcValue root) {
  Loaded l;
  const ParamTree tree(root, "/stage", [&](const std::string& line) { l.log.push_back(line); });
  try {
    load(tree, l);
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ParseNumber, AcceptsDecimalTextAndNothingElse) {
  double v = 0.0;
  ASSERT_TRUE(parseNumber("3.206e4", &v));
  EXPECT_NEAR(v, 32060.0, kTol);
  ASSERT_TRUE(parseNumber("-5.932e-1", &v));
  EXPECT_NEAR(v, -0.5932, kTol);
  ASSERT_TRUE(parseNumber("1E+6", &v));
  EXPECT_NEAR(v, 1e6, kTol);
  ASSERT_TRUE(parseNumber("7", &v));
  EXPECT_NEAR(v, 7.0, kTol);
  ASSERT_TRUE(parseNumber(".5", &v));
  EXPECT_NEAR(v, 0.5, kTol);
  for (const char* bad : {"", "fast", "1e", "e5", "1.0.0", " 1", "1 ", "nan", "inf", "0x10", "1e999", "+", "."}) {
    v = 42.0;
    EXPECT_FALSE(parseNumber(bad, &v)) << bad;
    EXPECT_NEAR(v, 42.0, kTol) << "untouched on refusal: " << bad;
  }
}

TEST(ParamTree, ShippedValuesLoadIncludingNumberStrings) {
  Loaded l;
  const ParamTree tree(shippedTree(), "/stage", [&](const std::string& line) { l.log.push_back(line); });
  load(tree, l);
  EXPECT_NEAR(l.demo.period, 5e-5, kTol);
  EXPECT_NEAR(l.demo.margin, 3e-5, kTol);
  EXPECT_EQ(l.demo.priority, 80);
  EXPECT_NEAR(l.demo.range[1], 10.0, kTol);  // an integer where a number is expected
  ASSERT_EQ(l.demo.coefficients.size(), 3u);
  EXPECT_NEAR(l.demo.coefficients[1], 4.794e4, kTol);
  EXPECT_TRUE(l.log.empty()) << "every key was given: no default used";
}

TEST(ParamTree, DefaultUsedIsLoggedWithItsValueAndFile) {
  XmlRpc::XmlRpcValue root = shippedTree();
  root["node"] = without(root["node"], "enabled");
  Loaded l;
  const ParamTree tree(root, "/stage", [&](const std::string& line) { l.log.push_back(line); });
  load(tree, l);
  ASSERT_EQ(l.log.size(), 1u);
  EXPECT_EQ(l.log[0], "/stage/node/enabled not set in config/node.yaml: using the default true");
}

TEST(ParamTree, MissingKeyNamesTheFullKeyAndTheFile) {
  XmlRpc::XmlRpcValue root = shippedTree();
  root["node"]["realtime"] = without(root["node"]["realtime"], "priority");
  EXPECT_EQ(errorOf(root), "/stage/node/realtime/priority (config/node.yaml): missing (required)");
}

TEST(ParamTree, WrongTypesAreRefusedNeverDefaulted) {
  XmlRpc::XmlRpcValue root = shippedTree();
  root["node"]["sample_period"] = std::string("fast");
  EXPECT_EQ(errorOf(root), "/stage/node/sample_period (config/node.yaml): must be a number, got a string 'fast'");
  root = shippedTree();
  root["node"]["realtime"]["priority"] = 80.0;
  EXPECT_EQ(errorOf(root), "/stage/node/realtime/priority (config/node.yaml): must be an integer, got a number 80");
  root = shippedTree();
  root["node"]["enabled"] = std::string("yes please");  // optional, but present: still checked
  EXPECT_EQ(errorOf(root), "/stage/node/enabled (config/node.yaml): must be true or false, got a string 'yes please'");
  root = shippedTree();
  root["node"]["range"] = list({1.0});
  EXPECT_EQ(errorOf(root), "/stage/node/range (config/node.yaml): must be a list of 2 numbers, got 1");
  root = shippedTree();
  root["node"]["numerator"][1] = std::string("4.794x4");
  EXPECT_EQ(errorOf(root),
            "/stage/node/numerator (config/node.yaml): element 1 must be a finite number, got a string '4.794x4'");
}

TEST(ParamTree, BrokenRuleNamesTheUsersKeyValueAndFile) {
  XmlRpc::XmlRpcValue root = shippedTree();
  root["node"]["realtime"]["priority"] = 500;
  // field "rt.priority" (the struct's name) -> key realtime/priority (the user's)
  EXPECT_EQ(errorOf(root), "/stage/node/realtime/priority (config/node.yaml) = 500: must be in 1..99");
  root = shippedTree();
  root["node"]["range"][1] = -3.0;
  EXPECT_EQ(errorOf(root), "/stage/node/range[1] (config/node.yaml) = -3: must be >= 0 V");
}

TEST(ParamTree, CrossConstraintNamesEveryKeyItRelates) {
  // Given a period changed to 1 us while the margin stays at 30 us
  XmlRpc::XmlRpcValue root = shippedTree();
  root["node"]["sample_period"] = 1e-6;
  // Then the message names the key that was changed as well as the one it collides with
  const std::string e = errorOf(root);
  EXPECT_EQ(e,
            "/stage/node/realtime/margin (config/node.yaml) = '3.0e-5', /stage/node/sample_period (config/node.yaml) = "
            "1e-06: margin must be in [0, period) s");
}

TEST(ParamTree, LaunchArgumentOverridesAreReportedAsTheirSource) {
  XmlRpc::XmlRpcValue root = shippedTree();
  root["node"]["sample_period"] = -1.0;
  root["node"]["config_overrides"]["sample_period"] = std::string("launch/node.launch arg period");
  EXPECT_EQ(errorOf(root), "/stage/node/sample_period (launch/node.launch arg period) = -1: must be > 0 s");
}

TEST(ParamTree, NearestConfigFileWinsAndUnrecordedSourcesAreLeftOut) {
  XmlRpc::XmlRpcValue root = shippedTree();
  root["node"]["realtime"]["config_file"] = std::string("config/realtime.yaml");
  const ParamTree tree(root, "/stage");
  EXPECT_EQ(tree.sourceOf("node/realtime/priority"), "config/realtime.yaml");
  EXPECT_EQ(tree.sourceOf("node/sample_period"), "config/node.yaml");
  EXPECT_EQ(tree.sourceOf("other/key"), "");
  EXPECT_EQ(tree.describe("other/key", true), "/stage/other/key");
}

TEST(Bindings, ElementAndNestedFieldsFallBackToTheirKey) {
  Bindings b;
  b.bind("safety.voltage_max", "stage/voltage_max");
  b.bind("nominal[0]", "nominal_plant/x");
  int element = -1;
  EXPECT_EQ(b.keysOf("safety.voltage_max[1]", &element), std::vector<std::string>{"stage/voltage_max"});
  EXPECT_EQ(element, 1);
  EXPECT_EQ(b.keysOf("nominal[0].denominator", &element), std::vector<std::string>{"nominal_plant/x"});
  EXPECT_EQ(element, -1);
  EXPECT_TRUE(b.keysOf("unbound").empty());
}

TEST(ConfigError, PrefixedKeepsTheRuleAndPrefixesEveryField) {
  const ConfigError e = ConfigError(std::vector<std::string>{"a", "b[1]"}, "must differ").prefixed("limits.");
  EXPECT_EQ(e.fields(), (std::vector<std::string>{"limits.a", "limits.b[1]"}));
  EXPECT_EQ(std::string(e.what()), "limits.a, limits.b[1]: must differ");
}
