// Tier-2 test of the driver's parameter layer, without a master: the real config/*.yaml loaded under
// /params_test as launch/driver.launch loads them (each file with its config_file, read by
// xystage_params::YamlParams, which types values as rosparam does): the shipped files load to the documented
// values, and each kind of malformed entry is refused with a message naming the full parameter and the file
// it came from. (driver_bad_params.test checks the same path through a master and the nodelet.)
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_driver/ros/ros_params.h"
#include "xystage_params/yaml_params.h"

using namespace xystage_driver;

namespace {
const std::string kNs = "/params_test";
const std::string kConfig = XYSTAGE_CONFIG_DIR;

std::vector<std::string> defaults_logged;

xystage_params::YamlParams& params() {
  static xystage_params::YamlParams p = [] {
    xystage_params::YamlParams y;
    y.load(kConfig + "/plant.yaml", "", "nominal_plant");
    y.load(kConfig + "/stage.yaml", "", "stage");
    y.load(kConfig + "/driver.yaml", "driver");
    y.load(kConfig + "/simulator.yaml", "driver/simulator");
    return y;
  }();
  return p;
}

DriverConfig loadAll() {
  // The tree fetchParamTree() would fetch, with the defaults captured instead of logged.
  const xystage_params::ParamTree tree =
      params().tree(kNs, [](const std::string& line) { defaults_logged.push_back(line); });
  return loadDriverConfig(tree, "driver");
}

XmlRpc::XmlRpcValue value(const std::string& v) { return XmlRpc::XmlRpcValue(v); }
XmlRpc::XmlRpcValue value(double v) { return XmlRpc::XmlRpcValue(v); }
XmlRpc::XmlRpcValue value(int v) { return XmlRpc::XmlRpcValue(v); }
XmlRpc::XmlRpcValue value(bool v) {
  return XmlRpc::XmlRpcValue(v);
}
XmlRpc::XmlRpcValue value(const XmlRpc::XmlRpcValue& v) {
  return v;
}
template <class T>
XmlRpc::XmlRpcValue value(const std::vector<T>& items) {
  XmlRpc::XmlRpcValue v;
  v.setSize(static_cast<int>(items.size()));
  for (std::size_t i = 0; i < items.size(); ++i) v[static_cast<int>(i)] = value(items[i]);
  return v;
}

/// Sets one parameter to a bad value for the scope of the test, then restores the original.
class ScopedParam {
 public:
  template <typename T>
  ScopedParam(const std::string& name, const T& v) : name_(name) {
    save();
    params().set(name_, value(v));
  }
  /// Removes the parameter for the scope of the test.
  explicit ScopedParam(const std::string& name) : name_(name) {
    save();
    params().erase(name_);
  }
  ScopedParam(const ScopedParam&) = delete;
  ScopedParam& operator=(const ScopedParam&) = delete;
  ~ScopedParam() {
    if (had_)
      params().set(name_, original_);
    else
      params().erase(name_);
  }

 private:
  void save() {
    const XmlRpc::XmlRpcValue* v = params().find(name_);
    had_ = v != nullptr;
    if (had_) original_ = *v;
  }
  std::string name_;
  XmlRpc::XmlRpcValue original_;
  bool had_ = false;
};

std::string loadError() {
  try {
    loadAll();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(RosParams, ShippedConfigurationLoadsToTheDocumentedValues) {
  defaults_logged.clear();
  const DriverConfig c = loadAll();
  EXPECT_NEAR(c.loop.sample_period, 5e-5, 1e-15);
  EXPECT_EQ(c.loop.pacing, Pacing::kLockstep);
  EXPECT_NEAR(c.loop.safety.slew_rate, 2e4, 1e-9);
  EXPECT_NEAR(c.loop.safety.position_max[kAxisX], 41e-6 + 2e-6, 1e-15);
  EXPECT_NEAR(c.loop.safety.voltage_max[kAxisY], 10.0, 1e-12);
  EXPECT_NEAR(c.loop.spin_margin, 3e-5, 1e-15);
  EXPECT_EQ(c.loop.on_missed_deadline, MissedDeadlinePolicy::kSkip);
  EXPECT_EQ(c.loop.lockstep_idle, LockstepIdle::kPause);
  EXPECT_EQ(c.loop.lockstep_idle_tail, 0u);
  EXPECT_NEAR(c.loop.stop_ramp_time, 0.5, 1e-12);
  EXPECT_EQ(c.simulator.seed, 1u);
  EXPECT_NEAR(c.simulator.hysteresis.loop_width, 0.12, 1e-12);
  EXPECT_NEAR(c.simulator.creep.per_decade, 0.02, 1e-12);
  EXPECT_NEAR(c.simulator.noise.position_rms, 1e-9, 1e-21);
  EXPECT_NEAR(c.simulator.cross_coupling.yx_db, -50.0, 1e-12);
  EXPECT_NEAR(c.simulator.cross_coupling.xy_db, -45.0, 1e-12);
  // config/plant.yaml is Eqs. (37)-(38) in m/V.
  EXPECT_NEAR(c.simulator.nominal[kAxisX].dcGain(), 3.715e-6, 0.001e-6);
  EXPECT_NEAR(c.simulator.nominal[kAxisY].dcGain(), 3.664e-6, 0.001e-6);
  EXPECT_NEAR(c.simulator.calibration[kAxisX].sensor_gain, 5e-6, 1e-18);
  EXPECT_EQ(c.publish.samples_per_block, 200u);
  EXPECT_EQ(defaults_logged, std::vector<std::string>{}) << "driver.yaml gives every key";
}

TEST(RosParams, YamlNumberStringsAreNumbers) {
  // PyYAML reads an exponent without a sign (3.206e4) as a string; the loader takes it as the number.
  ScopedParam p("nominal_plant/x/denominator",
                std::vector<std::string>{"1.0", "3.206e4", "4.279e9", "2.773e13", "3.518e14"});
  const DriverConfig c = loadAll();
  EXPECT_NEAR(c.simulator.nominal[kAxisX].dcGain(), 3.715e-6, 0.001e-6);
}

TEST(RosParams, AbsentOptionalKeyIsLoggedWithItsDefault) {
  ScopedParam p("driver/lockstep_start_on_subscriber");
  defaults_logged.clear();
  const DriverConfig c = loadAll();
  EXPECT_FALSE(c.lockstep_start_on_subscriber);
  ASSERT_EQ(defaults_logged.size(), 1u);
  EXPECT_NE(defaults_logged[0].find("/params_test/driver/lockstep_start_on_subscriber not set in "), std::string::npos)
      << defaults_logged[0];
  EXPECT_NE(defaults_logged[0].find("driver.yaml: using the default false"), std::string::npos) << defaults_logged[0];
}

TEST(RosParams, MissingKeyIsNamedWithItsFile) {
  ScopedParam p("driver/simulator/noise/position_rms");
  const std::string e = loadError();
  EXPECT_NE(e.find("/params_test/driver/simulator/noise/position_rms ("), std::string::npos) << e;
  EXPECT_NE(e.find("simulator.yaml): missing"), std::string::npos) << e;
}

TEST(RosParams, WrongTypeIsNamed) {
  ScopedParam p("driver/simulator/hysteresis/enabled", std::string("yes"));
  const std::string e = loadError();
  EXPECT_NE(e.find("/params_test/driver/simulator/hysteresis/enabled"), std::string::npos) << e;
  EXPECT_NE(e.find("true or false"), std::string::npos) << e;
}

TEST(RosParams, WrongListLengthIsNamed) {
  ScopedParam p("stage/travel_max", std::vector<double>{41e-6, 41e-6, 41e-6});
  const std::string e = loadError();
  EXPECT_NE(e.find("/params_test/stage/travel_max ("), std::string::npos) << e;
  EXPECT_NE(e.find("stage.yaml): must be a list of 2 numbers, got 3"), std::string::npos) << e;
}

TEST(RosParams, UnknownMissedDeadlinePolicyIsNamedWithTheAllowedValues) {
  ScopedParam p("driver/realtime/on_missed_deadline", std::string("catch_up"));
  const std::string e = loadError();
  EXPECT_NE(e.find("/params_test/driver/realtime/on_missed_deadline ("), std::string::npos) << e;
  EXPECT_NE(e.find("'skip' or 'contiguous', got 'catch_up'"), std::string::npos) << e;
}

TEST(RosParams, UnknownLockstepIdlePolicyIsNamedWithTheAllowedValues) {
  ScopedParam p("driver/lockstep_idle", std::string("sleep"));
  const std::string e = loadError();
  EXPECT_NE(e.find("/params_test/driver/lockstep_idle ("), std::string::npos) << e;
  EXPECT_NE(e.find("'pause' or 'run', got 'sleep'"), std::string::npos) << e;
  ScopedParam run("driver/lockstep_idle", std::string("run"));
  EXPECT_EQ(loadAll().loop.lockstep_idle, LockstepIdle::kRun);
}

TEST(RosParams, ChangedSamplePeriodIsNamedWhenItCollidesWithTheSpinMargin) {
  ScopedParam p("driver/sample_period", 1.0e-6);
  const std::string e = loadError();
  EXPECT_NE(e.find("/params_test/driver/sample_period ("), std::string::npos) << e;
  EXPECT_NE(e.find("driver.yaml) = 1e-06"), std::string::npos) << e;
  EXPECT_NE(e.find("/params_test/driver/realtime/spin_margin"), std::string::npos) << e;
}

TEST(RosParams, OutOfRangeValuesAreNamedWithTheAllowedRange) {
  {
    ScopedParam p("driver/simulator/hysteresis/loop_width", 0.4);
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/simulator/hysteresis/loop_width ("), std::string::npos) << e;
    EXPECT_NE(e.find("simulator.yaml) = 0.4: must be in [0, 1/3)"), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/realtime/priority", 500);
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/realtime/priority ("), std::string::npos) << e;
    EXPECT_NE(e.find("= 500: must be in 1..99"), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/pacing", std::string("turbo"));
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/pacing"), std::string::npos) << e;
    EXPECT_NE(e.find("turbo"), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/calibration/y/sensor_gain", 0.0);
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/calibration/y/sensor_gain ("), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/initial_voltage", std::vector<double>{0.0, 20.0});
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/initial_voltage[1] ("), std::string::npos) << e;
    EXPECT_NE(e.find("/params_test/stage/voltage_max[1] ("), std::string::npos) << e;
  }
  {
    ScopedParam b("driver/backend", std::string("comedi"));
    ScopedParam pacing("driver/pacing", std::string("realtime"));
    ScopedParam p("driver/comedi/ai_channels", std::vector<int>{0, 0});
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/comedi/ai_channels ("), std::string::npos) << e;
    EXPECT_NE(e.find("must differ"), std::string::npos) << e;
  }
  {
    ScopedParam p("nominal_plant/x/denominator", std::vector<double>{0.0, 1.0});
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/nominal_plant/x ("), std::string::npos) << e;
    EXPECT_NE(e.find("plant.yaml)"), std::string::npos) << e;
  }
  {  // (s + 4)(s - 1): a pole at +1 rad/s, refused by requireStablePlant naming the denominator
    ScopedParam n("nominal_plant/x/numerator", std::vector<double>{1e-6});
    ScopedParam d("nominal_plant/x/denominator", std::vector<double>{1.0, 3.0, -4.0});
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/nominal_plant/x/denominator ("), std::string::npos) << e;
    EXPECT_NE(e.find("pole at s = 1 "), std::string::npos) << e;
  }
  EXPECT_EQ(loadError(), "") << "every scoped change was restored";
}

// driver.launch loads the simulated stage's own plant under ~simulator/plant (the shipped plant.yaml by default):
// it, not the controller's nominal_plant (which a lab's identification replaces), is what the simulator perturbs.
TEST(RosParams, TheSimulatorsPlantIsItsOwnWhenGivenAndTheNominalOtherwise) {
  const double shipped_dc = loadAll().simulator.nominal[kAxisX].frequencyResponse(0.0).real();
  XmlRpc::XmlRpcValue plant;  // the whole subtree, so that the scope's end removes it entirely
  plant["nominal_plant"]["x"]["numerator"] = value(std::vector<double>{2.0e-6});
  plant["nominal_plant"]["x"]["denominator"] = value(std::vector<double>{1.0, 1.0e3});
  plant["nominal_plant"]["y"]["numerator"] = value(std::vector<double>{3.0e-6});
  plant["nominal_plant"]["y"]["denominator"] = value(std::vector<double>{1.0, 1.0e3});
  plant["nominal_plant"]["cross_coupling_db"]["yx"] = -60.0;
  plant["nominal_plant"]["cross_coupling_db"]["xy"] = -55.0;
  ScopedParam simulator_plant("driver/simulator/plant", plant);
  {
    ScopedParam changed("nominal_plant/x/numerator", std::vector<double>{8.0e-6, 0.0, 0.0, 2.0e9});
    const DriverConfig c = loadAll();
    EXPECT_NEAR(c.simulator.nominal[kAxisX].frequencyResponse(0.0).real(), 2.0e-9, 1e-15)
        << "the simulator's own plant (2e-6 / 1e3 m/V), not the changed nominal_plant";
    EXPECT_NEAR(c.simulator.nominal[kAxisY].frequencyResponse(0.0).real(), 3.0e-9, 1e-15);
    EXPECT_DOUBLE_EQ(c.simulator.cross_coupling.yx_db, -60.0);
  }
  EXPECT_NEAR(shipped_dc, 3.715e-6, 0.001e-6) << "without ~simulator/plant: nominal_plant, the paper's Gxx";
}

namespace {
/// One ~aux_inputs entry as rosparam loads it.
XmlRpc::XmlRpcValue auxEntry(const std::string& name, int channel, double scale = 1.0,
                             const std::string& source = "detector") {
  XmlRpc::XmlRpcValue e;
  e["name"] = name;
  e["channel"] = channel;
  e["scale"] = scale;
  e["unit"] = std::string("V");
  e["source"] = source;
  return e;
}
XmlRpc::XmlRpcValue auxList(const std::vector<XmlRpc::XmlRpcValue>& entries) {
  XmlRpc::XmlRpcValue v;
  v.setSize(static_cast<int>(entries.size()));
  for (std::size_t i = 0; i < entries.size(); ++i) v[static_cast<int>(i)] = entries[i];
  return v;
}
}  // namespace

TEST(RosParams, ShippedConfigurationHasNoAuxInputsAndTheDetectorOff) {
  const DriverConfig c = loadAll();
  EXPECT_TRUE(c.aux_inputs.empty());
  EXPECT_TRUE(c.comedi.aux_inputs.empty());
  EXPECT_FALSE(c.simulator.detector.enabled);
  EXPECT_EQ(c.simulator.detector.specimen.kind, "grating");
  EXPECT_NEAR(c.simulator.detector.specimen.grating.pitch, 1.0e-6, 1e-18);
  EXPECT_NEAR(c.simulator.detector.bandwidth, 2.0e3, 1e-9);
}

TEST(RosParams, DetectorExampleLoadsOneDetectorInput) {
  xystage_params::YamlParams y;
  y.load(kConfig + "/plant.yaml", "", "nominal_plant");
  y.load(kConfig + "/stage.yaml", "", "stage");
  y.load(kConfig + "/driver.yaml", "driver");
  y.load(kConfig + "/simulator.yaml", "driver/simulator");
  y.load(kConfig + "/detector_grating.yaml", "driver");
  const DriverConfig c = loadDriverConfig(y.tree(kNs, nullptr), "driver");
  ASSERT_EQ(c.aux_inputs.size(), 1u);
  EXPECT_EQ(c.aux_inputs[0].input.name, "detector");
  EXPECT_EQ(c.aux_inputs[0].input.channel, 2);
  EXPECT_EQ(c.aux_inputs[0].source, "detector");
  EXPECT_TRUE(c.simulator.detector.enabled);
  EXPECT_NEAR(c.simulator.detector.noise_rms, 1e-3, 1e-15);  // simulator.yaml's values stay
  ASSERT_EQ(c.simulator.aux_inputs.size(), 1u);              // copied to the simulator
}

TEST(RosParams, AuxInputRefusalsNameTheEntrysKey) {
  ScopedParam detector("driver/simulator/detector/enabled", true);
  {
    ScopedParam p("driver/aux_inputs", auxList({auxEntry("pd", 2), auxEntry("pd", 3)}));
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/aux_inputs[0]/name"), std::string::npos) << e;
    EXPECT_NE(e.find("/params_test/driver/aux_inputs[1]/name"), std::string::npos) << e;
    EXPECT_NE(e.find("'pd' is used twice"), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/aux_inputs",
                  auxList({auxEntry("a", 2), auxEntry("b", 3), auxEntry("c", 4), auxEntry("d", 5), auxEntry("e", 6)}));
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/aux_inputs"), std::string::npos) << e;
    EXPECT_NE(e.find("at most 4 inputs, got 5"), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/aux_inputs", auxList({auxEntry("pd", 2, std::nan(""))}));
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/aux_inputs[0]/scale"), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/aux_inputs", auxList({auxEntry("pd", -3)}));
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/aux_inputs[0]/channel"), std::string::npos) << e;
    EXPECT_NE(e.find("channel >= 0"), std::string::npos) << e;
  }
  {
    XmlRpc::XmlRpcValue entry = auxEntry("pd", 2);
    entry["channel"] = std::string("two");
    ScopedParam p("driver/aux_inputs", auxList({entry}));
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/aux_inputs[0]/channel"), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/aux_inputs", auxList({auxEntry("pd", 2, 1.0, "laser")}));
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/aux_inputs[0]/source"), std::string::npos) << e;
    EXPECT_NE(e.find("'detector' or 'ground', got 'laser'"), std::string::npos) << e;
  }
}

TEST(RosParams, DetectorSourceWithTheDetectorOffNamesBothKeys) {
  ScopedParam p("driver/aux_inputs", auxList({auxEntry("pd", 2)}));
  const std::string e = loadError();
  EXPECT_NE(e.find("/params_test/driver/aux_inputs[0]/source"), std::string::npos) << e;
  EXPECT_NE(e.find("/params_test/driver/simulator/detector/enabled"), std::string::npos) << e;
}

TEST(RosParams, DetectorRefusalsNameTheKey) {
  ScopedParam p("driver/simulator/detector/specimen/grating/pitch", -1.0e-6);
  const std::string e = loadError();
  EXPECT_NE(e.find("/params_test/driver/simulator/detector/specimen/grating/pitch ("), std::string::npos) << e;
  EXPECT_NE(e.find("must be > 0 m"), std::string::npos) << e;
}

TEST(RosParams, ImageSpecimenThatCannotBeReadIsNamedWithItsKey) {
  ScopedParam kind("driver/simulator/detector/specimen/kind", std::string("image"));
  ScopedParam on("driver/simulator/detector/enabled", true);
  ScopedParam file("driver/simulator/detector/specimen/image/file", std::string("/nonexistent/specimen.png"));
  // The file is read when the stage is built; the parameters themselves are valid.
  const DriverConfig c = loadAll();
  EXPECT_EQ(c.simulator.detector.specimen.image.file, "/nonexistent/specimen.png");
  EXPECT_NEAR(c.simulator.detector.specimen.image.pixel_size, 1e-7, 1e-19);
  try {
    makeSpecimen(c.simulator.detector.specimen);
    FAIL() << "a missing PNG was accepted";
  } catch (const xystage_params::ConfigError& e) {
    EXPECT_EQ(e.fields(), std::vector<std::string>{"image.file"});
    EXPECT_NE(std::string(e.what()).find("/nonexistent/specimen.png"), std::string::npos) << e.what();
  }
}
