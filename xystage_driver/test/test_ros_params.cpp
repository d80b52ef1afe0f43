// Tier-2 test of the ROS parameter layer (run by test/driver_params.test, which loads the real
// config/*.yaml under /params_test): the shipped files load to the documented values, and each kind of
// malformed entry is refused with a message naming the full parameter.
#include <string>

#include <gtest/gtest.h>
#include <ros/ros.h>

#include "xystage_driver/ros_params.h"

using namespace xystage_driver;

namespace {
const std::string kNs = "/params_test";

struct Loaded {
  SimulatorConfig simulator;
  LoopConfig loop;
  ComediConfig comedi;
};

Loaded loadAll() {
  const ParamReader parent{ros::NodeHandle(kNs)};
  const ParamReader driver = parent.child("driver");
  const DeviceLimits limits = loadStageLimits(parent.child("stage"));
  const auto calibration = loadCalibration(driver.child("calibration"));
  Loaded l;
  l.loop = loadLoopConfig(driver, limits);
  l.simulator = loadSimulatorConfig(driver.child("simulator"), parent.child("nominal_plant"), limits, calibration,
                                    l.loop.sample_period);
  l.comedi = loadComediConfig(driver.child("comedi"), limits, calibration);
  return l;
}

/// Sets one parameter to a bad value for the scope of the test, then restores the original.
class ScopedParam {
 public:
  template <typename T>
  ScopedParam(const std::string& name, const T& value) : name_(kNs + "/" + name) {
    had_ = ros::param::get(name_, original_);
    ros::param::set(name_, value);
  }
  /// Removes the parameter for the scope of the test.
  explicit ScopedParam(const std::string& name) : name_(kNs + "/" + name) {
    had_ = ros::param::get(name_, original_);
    ros::param::del(name_);
  }
  ScopedParam(const ScopedParam&) = delete;
  ScopedParam& operator=(const ScopedParam&) = delete;
  ~ScopedParam() {
    if (had_) ros::param::set(name_, original_);
    else ros::param::del(name_);
  }

 private:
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
  const Loaded l = loadAll();
  EXPECT_NEAR(l.loop.sample_period, 5e-5, 1e-15);
  EXPECT_EQ(l.loop.pacing, Pacing::kLockstep);
  EXPECT_NEAR(l.loop.safety.slew_rate, 2e4, 1e-9);
  EXPECT_NEAR(l.loop.safety.position_max[kAxisX], 41e-6 + 2e-6, 1e-15);
  EXPECT_NEAR(l.loop.safety.voltage_max[kAxisY], 10.0, 1e-12);
  EXPECT_EQ(l.simulator.seed, 1u);
  EXPECT_NEAR(l.simulator.hysteresis.loop_width, 0.12, 1e-12);
  EXPECT_NEAR(l.simulator.creep.per_decade, 0.02, 1e-12);
  EXPECT_NEAR(l.simulator.noise.position_rms, 1e-9, 1e-21);
  EXPECT_NEAR(l.simulator.cross_coupling.yx_db, -50.0, 1e-12);
  EXPECT_NEAR(l.simulator.cross_coupling.xy_db, -45.0, 1e-12);
  // config/plant.yaml is Eqs. (37)-(38) in m/V (including its "4.794e4"-style numbers YAML reads as strings).
  EXPECT_NEAR(l.simulator.nominal[kAxisX].dcGain(), 3.715e-6, 0.001e-6);
  EXPECT_NEAR(l.simulator.nominal[kAxisY].dcGain(), 3.664e-6, 0.001e-6);
  EXPECT_NEAR(l.simulator.calibration[kAxisX].sensor_gain, 5e-6, 1e-18);
  EXPECT_EQ(l.comedi.device_file, "/dev/comedi0");
  EXPECT_EQ(l.comedi.ai_channels[kAxisY], 1);
}

TEST(RosParams, MissingKeyIsNamed) {
  ScopedParam p("driver/simulator/noise/position_rms");
  const std::string e = loadError();
  EXPECT_NE(e.find("/params_test/driver/simulator/noise/position_rms"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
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
  EXPECT_NE(e.find("/params_test/stage/travel_max"), std::string::npos) << e;
  EXPECT_NE(e.find("2 elements"), std::string::npos) << e;
}

TEST(RosParams, OutOfRangeValuesAreNamedWithTheAllowedRange) {
  {
    ScopedParam p("driver/simulator/hysteresis/loop_width", 0.4);
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/simulator/hysteresis/loop_width"), std::string::npos) << e;
    EXPECT_NE(e.find("[0, 1/3)"), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/realtime/spin_margin", 1e-4);
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/realtime/spin_margin"), std::string::npos) << e;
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
    EXPECT_NE(e.find("/params_test/driver/calibration/y/sensor_gain"), std::string::npos) << e;
  }
  {
    ScopedParam p("driver/comedi/ai_channels", std::vector<int>{0, 0});
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/driver/comedi"), std::string::npos) << e;
    EXPECT_NE(e.find("ai_channels"), std::string::npos) << e;
  }
  {
    ScopedParam p("nominal_plant/x/denominator", std::vector<double>{0.0, 1.0});
    const std::string e = loadError();
    EXPECT_NE(e.find("/params_test/nominal_plant/x"), std::string::npos) << e;
  }
  EXPECT_EQ(loadError(), "") << "every scoped change was restored";
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_ros_params");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
