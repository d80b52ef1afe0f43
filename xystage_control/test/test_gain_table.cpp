// The gain table (tier 1): every entry addresses its own PidGains member, names follow one rule.
#include <cmath>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "xystage_control/control/gain_table.h"

namespace xystage_control {
namespace {

constexpr double kExact = 1e-12;

TEST(GainTable, EachEntryReadsAndWritesItsOwnMember) {
  // Given distinct values written through the table, each entry reads back its own and nothing else moved.
  PidGains g;
  const GainTable& table = gainTable();
  for (std::size_t i = 0; i < table.size(); ++i) {
    const double v = table[i].kind == GainField::Kind::kAntiWindup ? 1.0 : 10.0 + i;
    table[i].set(g, v);
  }
  for (std::size_t i = 0; i < table.size(); ++i) {
    const double v = table[i].kind == GainField::Kind::kAntiWindup ? 1.0 : 10.0 + i;
    EXPECT_NEAR(table[i].get(g), v, kExact) << table[i].key;
  }
  // Cross-check against the members by name.
  EXPECT_NEAR(g.kp, 10.0, kExact);
  EXPECT_NEAR(g.ki, 11.0, kExact);
  EXPECT_NEAR(g.kd, 12.0, kExact);
  EXPECT_NEAR(g.derivative_filter_time, 13.0, kExact);
  EXPECT_EQ(g.anti_windup, AntiWindup::kConditionalIntegration);
  EXPECT_NEAR(g.tracking_time, 15.0, kExact);
  EXPECT_NEAR(g.notches[0].frequency, 16.0, kExact);
  EXPECT_NEAR(g.notches[0].width, 17.0, kExact);
  EXPECT_NEAR(g.notches[0].depth, 18.0, kExact);
  EXPECT_NEAR(g.notches[1].frequency, 19.0, kExact);
  EXPECT_NEAR(g.notches[1].width, 20.0, kExact);
  EXPECT_NEAR(g.notches[1].depth, 21.0, kExact);
  EXPECT_NEAR(g.output_max, PidGains{}.output_max, kExact) << "limits are not gains of the table";
}

TEST(GainTable, ReconfigureNamesAreAxisUnderscoreKeyWithSlashesFlattened) {
  std::set<std::string> names;
  for (const GainField& f : gainTable()) names.insert(reconfigureName("y", f));
  EXPECT_EQ(names.size(), kGainFieldCount) << "two keys map to one name";
  EXPECT_EQ(names.count("y_kp"), 1u);
  EXPECT_EQ(names.count("y_notch2_depth"), 1u);
  EXPECT_EQ(names.count("y_anti_windup"), 1u);
}

TEST(GainTable, FixedFallbacksAreTheDocumentedDefaults) {
  // config/controller.yaml's comments and cfg/Gains.cfg: conditional integration, notches off with 50 Hz width.
  for (const GainField& f : gainTable()) {
    const std::string key = f.key;
    if (key == "anti_windup") EXPECT_NEAR(f.fixed, 1.0, kExact);
    if (key.find("/width") != std::string::npos) EXPECT_NEAR(f.fixed, 50.0, kExact) << key;
    if (key.find("/frequency") != std::string::npos) EXPECT_NEAR(f.fixed, 0.0, kExact) << key;
    if (key == "kp" || key == "ki") EXPECT_EQ(f.fallback, GainField::Fallback::kDerived) << key;
  }
}

TEST(GainTable, AntiWindupNamesRoundTripAndOthersAreRefused) {
  AntiWindup a = AntiWindup::kBackCalculation;
  ASSERT_TRUE(antiWindupFromName("conditional_integration", &a));
  EXPECT_EQ(a, AntiWindup::kConditionalIntegration);
  EXPECT_STREQ(antiWindupName(a), "conditional_integration");
  ASSERT_TRUE(antiWindupFromName(antiWindupName(AntiWindup::kBackCalculation), &a));
  EXPECT_EQ(a, AntiWindup::kBackCalculation);
  EXPECT_FALSE(antiWindupFromName("clamping", &a));
}

TEST(GainTable, DescriptionListsEveryKeyWithValueUnitAndSource) {
  PidGains g;
  g.kp = 1.239e7;
  g.anti_windup = AntiWindup::kConditionalIntegration;
  GainSources sources;
  sources.fill(GainSource::kDefault);
  sources[0] = GainSource::kYaml;
  sources[1] = GainSource::kDerived;
  const std::string text = describeGains(g, &sources);
  EXPECT_EQ(text.rfind("kp 1.239e+07 V/m (from YAML), ki 0 V/(m s) (derived), kd 0 V s/m (default)", 0), 0u) << text;
  EXPECT_NE(text.find("anti_windup conditional_integration (default)"), std::string::npos) << text;
  EXPECT_NE(text.find("notch2/depth 0 (default)"), std::string::npos) << text;
  const std::string plain = describeGains(g);
  EXPECT_EQ(plain.rfind("kp 1.239e+07 V/m, ki 0 V/(m s), kd 0 V s/m,", 0), 0u) << plain;
  EXPECT_EQ(plain.find("default"), std::string::npos) << "no sources without a source list: " << plain;
}

// Issue 11 item 2c: dynamic_reconfigure clamps to the .cfg range (now +-kReconfigureBound) before the callback, so
// the callback checks finiteness and the real range itself, naming the full key.
TEST(GainValues, NanInfAndOutOfRangeAreRefusedNamingTheKey) {
  PidGains g;
  g.kp = 1.0e7;
  g.ki = 1.0e9;
  for (NotchSpec& n : g.notches) n.width = 50.0;  // the table's fallback; 0 (a bare NotchSpec) is out of range
  EXPECT_EQ(checkGainValues(g, "x", "/xystage/controller/"), "");
  PidGains bad = g;
  bad.kp = std::nan("");
  EXPECT_EQ(checkGainValues(bad, "x", "/xystage/controller/"), "/xystage/controller/x_kp is not finite (NaN)");
  bad = g;
  bad.ki = kReconfigureBound;  // what dynamic_reconfigure makes of +inf
  EXPECT_EQ(checkGainValues(bad, "y", ""), "y_ki is not finite (+inf)");
  bad = g;
  bad.kp = -5.0;  // the old .cfg range would have turned this into 0 silently
  EXPECT_EQ(checkGainValues(bad, "x", ""), "x_kp = -5 V/m is outside its range 0 .. 1e+09 V/m");
  bad = g;
  bad.kp = 2.0e9;
  EXPECT_EQ(checkGainValues(bad, "x", ""), "x_kp = 2e+09 V/m is outside its range 0 .. 1e+09 V/m");
  bad = g;
  bad.notches[1].width = 0.05;
  EXPECT_EQ(checkGainValues(bad, "y", ""), "") << "an idle notch's width is not used";
  bad.notches[1].frequency = 300.0;
  EXPECT_EQ(checkGainValues(bad, "y", ""), "y_notch2_width = 0.05 Hz is outside its range 0.1 .. 5000 Hz");
}

}  // namespace
}  // namespace xystage_control
