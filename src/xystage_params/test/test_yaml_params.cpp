// The loader reading YAML files without a master (yaml_params.h): scalars typed as rosparam types them, a
// file merged under its namespace with its config_file recorded, so that a refused key names its file
// exactly as it does when a launch file loaded it.
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "xystage_params/yaml_params.h"

using namespace xystage_params;

namespace {
constexpr double kTol = 1e-12;

/// A YAML file in /tmp for the scope of the test.
class TempYaml {
 public:
  explicit TempYaml(const std::string& text) : path_("/tmp/xystage_params_test_" + std::to_string(counter_++) + ".yaml") {
    std::ofstream(path_) << text;
  }
  ~TempYaml() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::string path_;
};

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(YamlParams, ScalarsAreTypedAsRosparamTypesThem) {
  XmlRpc::XmlRpcValue v = toXmlRpc(YAML::Load("{i: 5, d: 1.5, e: 3.206e4, b: true, y: no, q: \"7\", s: fast}"));
  EXPECT_EQ(v["i"].getType(), XmlRpc::XmlRpcValue::TypeInt);
  EXPECT_EQ(v["d"].getType(), XmlRpc::XmlRpcValue::TypeDouble);
  // YAML 1.1 reads an exponent without a '.' as a string; the loader's number rule still takes it.
  EXPECT_EQ(v["e"].getType(), XmlRpc::XmlRpcValue::TypeString);
  EXPECT_EQ(v["b"].getType(), XmlRpc::XmlRpcValue::TypeBoolean);
  EXPECT_EQ(v["y"].getType(), XmlRpc::XmlRpcValue::TypeBoolean);
  EXPECT_EQ(v["q"].getType(), XmlRpc::XmlRpcValue::TypeString) << "quoted stays a string";
  EXPECT_EQ(v["s"].getType(), XmlRpc::XmlRpcValue::TypeString);
}

TEST(YamlParams, LoadedFileIsMergedUnderItsNamespaceAndNamedInErrors) {
  const TempYaml driver("sample_period: 5.0e-5\nrealtime: {priority: 80}\n");
  const TempYaml plant("nominal_plant:\n  x: {gain: 3.206e4}\n");
  YamlParams params;
  params.load(driver.path(), "driver").load(plant.path(), "", "nominal_plant");
  params.set("driver/realtime/extra", XmlRpc::XmlRpcValue(1));
  const ParamTree tree = params.tree("/xystage");
  EXPECT_EQ(tree.sourceOf("driver/realtime/priority"), driver.path());
  EXPECT_EQ(tree.sourceOf("nominal_plant/x/gain"), plant.path());
  ASSERT_NE(tree.find("driver/realtime/extra"), nullptr) << "set() merges into a loaded namespace";

  Bindings b;
  double gain = 0.0;
  tree.section("nominal_plant/x", &b).get("gain", gain);
  EXPECT_NEAR(gain, 3.206e4, kTol);
  const std::string e = errorOf([&] {
    std::string s;
    tree.section("driver", &b).get("realtime/priority", s);
  });
  EXPECT_EQ(e, "/xystage/driver/realtime/priority (" + driver.path() + "): must be a string, got an integer 80");

  params.erase("driver/sample_period");
  double period = 0.0;
  const ParamTree without = params.tree("/xystage");
  EXPECT_EQ(errorOf([&] { without.section("driver", &b).get("sample_period", period); }),
            "/xystage/driver/sample_period (" + driver.path() + "): missing (required)");
}

TEST(YamlParams, UnreadableFileIsNamed) {
  YamlParams params;
  const std::string e = errorOf([&] { params.load("/nonexistent/xystage.yaml"); });
  EXPECT_EQ(e.rfind("/nonexistent/xystage.yaml: cannot read YAML", 0), 0u) << e;
  const TempYaml list("- 1\n- 2\n");
  EXPECT_EQ(errorOf([&] { params.load(list.path()); }), list.path() + ": must hold a dictionary of parameters");
}
