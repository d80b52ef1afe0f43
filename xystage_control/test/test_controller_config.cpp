// The ROS side of the gain table: the dynamic_reconfigure parameters generated from cfg/Gains.cfg are exactly
// the table's names (so the two definitions cannot drift apart), with the types the mapping expects, and a
// GainsConfig maps onto PidGains through the table. No ROS master needed.
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "controller_config.h"
#include "xystage_control/gain_table.h"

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
    EXPECT_EQ(from_table.count(name), 1u) << "cfg/Gains.cfg has " << name << " (" << type << "), the gain table does not";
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

}  // namespace
}  // namespace xystage_control
