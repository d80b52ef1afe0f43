// The guards around the design services: plausible hinge sizes, the start-point cap, the time budget and
// how NLopt's result codes read (issue 11 item 9).
#include <chrono>
#include <string>

#include <gtest/gtest.h>

#include "test_util.h"
#include "xystage_model/design.h"

using namespace xystage_model;

namespace {
constexpr double kBudgetOverrun = 1.0;  // s beyond the budget: one NLopt iteration plus the final evaluation

bool mentions(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}
}  // namespace

TEST(PlausibleSection, thePapersDesignAndTheBoundsOfTheSizeRangeArePlausible) {
  EXPECT_EQ(implausibleSection({0.012, 0.020, 0.0008}, "design"), "");
  EXPECT_EQ(implausibleSection({kMaxSectionSize, kMaxSectionSize, kMinSectionSize}, "design"), "");
}

TEST(PlausibleSection, aPicometreThicknessIsRefusedNamingTheField) {
  EXPECT_EQ(implausibleSection({0.012, 0.020, 1e-12}, "design"),
            "design.hinge_thickness: 1e-12 m is outside 1e-05 .. 1 m");
}

TEST(PlausibleSection, a1e300MetreLengthIsRefusedNamingTheField) {
  EXPECT_EQ(implausibleSection({1e300, 0.020, 0.0008}, "start_points[2]"),
            "start_points[2].hinge_length: 1e+300 m is outside 1e-05 .. 1 m");
}

TEST(PlausibleSection, aWidthJustAboveOneMetreIsRefused) {
  EXPECT_TRUE(mentions(implausibleSection({0.012, 1.01, 0.0008}, "design"), "design.hinge_width: 1.01 m"));
}

TEST(PlausibleSection, aThicknessNotBelowTheLengthIsRefused) {
  EXPECT_EQ(implausibleSection({0.010, 0.020, 0.010}, "lower_bound"),
            "lower_bound.hinge_thickness: 0.01 m must be below hinge_length (0.01 m)");
}

TEST(NloptOutcome, everyNegativeCodeIsAFailureWithNloptsName) {
  EXPECT_TRUE(nloptOutcome(-1).failed);
  EXPECT_EQ(nloptOutcome(-1).reason, "FAILURE");
  EXPECT_EQ(nloptOutcome(-2, "bounds").reason, "INVALID_ARGS (bounds)");
  EXPECT_EQ(nloptOutcome(-3).reason, "OUT_OF_MEMORY");
  EXPECT_TRUE(nloptOutcome(-4).failed);
  EXPECT_EQ(nloptOutcome(-4).reason, "ROUNDOFF_LIMITED");
  EXPECT_TRUE(nloptOutcome(-5).failed);
  EXPECT_EQ(nloptOutcome(-5).reason, "FORCED_STOP");
}

TEST(NloptOutcome, positiveCodesAreNotFailuresAndMaxtimeIsOutOfTime) {
  for (int code = 1; code <= 6; ++code) {
    EXPECT_FALSE(nloptOutcome(code).failed) << code;
    EXPECT_EQ(nloptOutcome(code).out_of_time, code == 6) << code;
  }
  EXPECT_EQ(nloptOutcome(4).reason, "XTOL_REACHED");
  EXPECT_EQ(nloptOutcome(6).reason, "MAXTIME_REACHED");
}

class OptimizerGuards : public ::testing::Test {
 protected:
  OptimizerGuards() : mechanism_(test::paperStage()), config_(test::paperConfig()) {}
  Mechanism mechanism_;
  ModelConfig config_;
};

TEST_F(OptimizerGuards, moreThanTheCapOfStartPointsIsRefused) {
  OptimizerConfig o = config_.optimizer;
  o.start_points.assign(kMaxStartPoints + 1, o.start_points.front());
  try {
    optimizeDesign(mechanism_, config_.parameters, config_.design, o);
    FAIL() << "17 start points accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "start_points: 17 given, at most 16");
  }
}

TEST_F(OptimizerGuards, aNonPositiveTimeBudgetIsRefused) {
  OptimizerConfig o = config_.optimizer;
  o.time_budget = 0.0;
  EXPECT_THROW(optimizeDesign(mechanism_, config_.parameters, config_.design, o), std::invalid_argument);
}

TEST_F(OptimizerGuards, aSpentTimeBudgetStopsTheRunsAndSaysSo) {
  OptimizerConfig o = config_.optimizer;
  o.start_points.assign(kMaxStartPoints, o.start_points.front());
  // s: below one model evaluation, so the first start point always runs out (50 ms let a fast machine converge)
  o.time_budget = 1e-4;
  const auto start = std::chrono::steady_clock::now();
  const OptimizationResult r = optimizeDesign(mechanism_, config_.parameters, config_.design, o);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(r.budget_exhausted);
  EXPECT_LT(r.runs.size(), kMaxStartPoints);
  EXPECT_EQ(r.skipped_start_points, static_cast<int>(kMaxStartPoints - r.runs.size()));
  EXPECT_LT(elapsed, o.time_budget + kBudgetOverrun);
  ASSERT_FALSE(r.runs.empty());
  EXPECT_EQ(r.runs.front().status, "MAXTIME_REACHED");
  EXPECT_FALSE(r.runs.front().converged);
}
