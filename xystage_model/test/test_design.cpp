// Sec. IV.A design checks and the optimisation, on the reconstructed stage.
#include <algorithm>

#include <gtest/gtest.h>

#include "test_util.h"
#include "xystage_model/design.h"

using namespace xystage_model;

namespace {
constexpr double kAboutTol = 0.10;  // "about 23 MPa", "about 70 N"
constexpr double kWorkspaceTol = 0.03;

const ConstraintResult& constraint(const DesignEvaluation& ev, const std::string& name) {
  for (const ConstraintResult& c : ev.constraints) {
    if (c.name == name) {
      return c;
    }
  }
  throw std::out_of_range(name);
}
}  // namespace

class DesignChecks : public ::testing::Test {
 protected:
  DesignChecks()
      : mechanism_(test::paperStage()),
        config_(test::paperConfig()),
        evaluation_(evaluateDesign(mechanism_, config_.parameters, config_.design)) {}
  Mechanism mechanism_;
  ModelConfig config_;
  DesignEvaluation evaluation_;
};

TEST_F(DesignChecks, nominalStressIsAbout23MPa) {
  // Eq. (33) without stress concentration, one axis at full stroke (the paper's case)
  EXPECT_NEAR(evaluation_.single_axis_stress / 23e6, 1.0, kAboutTol) << evaluation_.single_axis_stress;
  EXPECT_NEAR(evaluation_.max_stress, 2.0 * evaluation_.nominal_stress, 1e-6 * evaluation_.max_stress);
  EXPECT_GE(evaluation_.nominal_stress, evaluation_.single_axis_stress);
}

TEST_F(DesignChecks, workspaceIs41Microns) {
  EXPECT_NEAR(evaluation_.workspace / 41e-6, 1.0, kWorkspaceTol) << evaluation_.workspace;
}

TEST_F(DesignChecks, maxDrivingForceIsAbout70N) {
  EXPECT_NEAR(evaluation_.max_driving_force / 70.0, 1.0, kAboutTol) << evaluation_.max_driving_force;
}

TEST_F(DesignChecks, allConstraintsAreMetAtThePapersDesign) {
  for (const ConstraintResult& c : evaluation_.constraints) {
    EXPECT_TRUE(c.satisfied) << c.name << " value " << c.value << " limit " << c.limit;
  }
  EXPECT_TRUE(evaluation_.feasible);
  EXPECT_GE(evaluation_.rotational_frequency / evaluation_.translational_frequency, 2.0);
}

TEST_F(DesignChecks, aShortThickLeafViolatesSlendernessAndWorkspace) {
  // Given t = 1.5 mm at l = 8 mm (l < 15 t: a leaf 190 times stiffer than the design)
  ModelParameters p = config_.parameters;
  p.section = {0.008, 0.020, 0.0015};
  const DesignEvaluation ev = evaluateDesign(mechanism_, p, config_.design);
  // Then l >= 15 t and the workspace are violated and the design is infeasible
  EXPECT_FALSE(constraint(ev, "l_over_t").satisfied);
  EXPECT_FALSE(constraint(ev, "workspace").satisfied);
  EXPECT_FALSE(ev.feasible);
}

TEST_F(DesignChecks, evaluationRejectsANegativeThickness) {
  ModelParameters p = config_.parameters;
  p.section.thickness = -0.0008;
  EXPECT_THROW(evaluateDesign(mechanism_, p, config_.design), std::invalid_argument);
}

TEST_F(DesignChecks, optimisationFromSeveralStartsIsFeasibleWithSlendernessActive) {
  const OptimizationResult r = optimizeDesign(mechanism_, config_.parameters, config_.design, config_.optimizer);
  ASSERT_EQ(r.runs.size(), config_.optimizer.start_points.size());
  ASSERT_GE(config_.optimizer.start_points.size(), 3u);
  ASSERT_GE(r.best, 0);
  for (const OptimizationRun& run : r.runs) {
    EXPECT_TRUE(run.converged) << run.status;
    EXPECT_TRUE(run.evaluation.feasible);
    EXPECT_NE(std::find(run.active_constraints.begin(), run.active_constraints.end(), "l_over_t"),
              run.active_constraints.end());
    EXPECT_NEAR(run.optimum.length / run.optimum.thickness, 15.0, 0.05);
    // no lower than the paper's design point in the same model (the objective is flat along l = 15 t)
    EXPECT_GE(run.evaluation.translational_frequency, evaluation_.translational_frequency * (1.0 - 1e-4));
  }
}

TEST_F(DesignChecks, optimisationRejectsAStartOutsideTheBounds) {
  OptimizerConfig o = config_.optimizer;
  o.start_points = {{0.030, 0.020, 0.0008}};
  EXPECT_THROW(optimizeDesign(mechanism_, config_.parameters, config_.design, o), std::invalid_argument);
  o.start_points.clear();
  EXPECT_THROW(optimizeDesign(mechanism_, config_.parameters, config_.design, o), std::invalid_argument);
  o = config_.optimizer;
  o.algorithm = "GN_DIRECT";
  EXPECT_THROW(optimizeDesign(mechanism_, config_.parameters, config_.design, o), std::invalid_argument);
}

TEST_F(DesignChecks, optimumIsAtTheLongestLeafOnTheSlendernessLimit) {
  // The objective is flat in b (stiffness and mass both scale with b) and rises slowly along l = 15 t, so
  // the gradient-based optimum sits at l = l_max = 20 mm, t = l / 15.
  const OptimizationResult r = optimizeDesign(mechanism_, config_.parameters, config_.design, config_.optimizer);
  ASSERT_EQ(config_.optimizer.algorithm, "LD_SLSQP");
  for (const OptimizationRun& run : r.runs) {
    EXPECT_NEAR(run.optimum.length, config_.design.limits.upper_bound.length, 1e-6);
    EXPECT_NE(std::find(run.active_constraints.begin(), run.active_constraints.end(), "hinge_length_max"),
              run.active_constraints.end());
  }
}

TEST_F(DesignChecks, derivativeFreeCobylaStopsOnTheFlatRidgeWithinOnePercent) {
  OptimizerConfig o = config_.optimizer;
  o.algorithm = "LN_COBYLA";
  const OptimizationResult cobyla = optimizeDesign(mechanism_, config_.parameters, config_.design, o);
  const OptimizationResult slsqp = optimizeDesign(mechanism_, config_.parameters, config_.design, config_.optimizer);
  ASSERT_GE(cobyla.best, 0);
  ASSERT_GE(slsqp.best, 0);
  const double best = slsqp.runs[slsqp.best].evaluation.translational_frequency;
  for (const OptimizationRun& run : cobyla.runs) {
    EXPECT_TRUE(run.evaluation.feasible);
    EXPECT_NEAR(run.optimum.length / run.optimum.thickness, 15.0, 0.05);
    EXPECT_NEAR(run.evaluation.translational_frequency / best, 1.0, 0.01);  // measured: up to 0.52 % below
  }
}
