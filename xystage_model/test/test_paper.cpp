// The reconstructed stage against the paper's numbers, with the tolerances of issue 3. The geometry is a
// reconstruction (Fig. 10 is missing); README.md says which numbers it pins and which it cannot.
#include <cmath>
#include <cstdio>
#include <tuple>

#include <gtest/gtest.h>

#include "test_util.h"
#include "xystage_model/stage_model.h"

using namespace xystage_model;

namespace {
// Tolerances of the "Done when" list (relative).
constexpr double kTranslationalStiffnessTol = 0.03;
constexpr double kDirectComplianceTol = 0.03;
constexpr double kThetaZStiffnessTol = 0.10;
constexpr double kOutOfPlaneStiffnessTol = 0.35;
constexpr double kLoaded2kgTol = 0.06;
constexpr double kLoaded5kgTol = 0.04;
constexpr double kUnloadedTranslationalTol = 0.15;
constexpr double kHigherModeFactor = 2.0;
// "Zero to round-off": relative to the direct term, a few hundred ulps of double.
constexpr double kRoundOff = 1e-13;

class PaperStage : public ::testing::Test {
 protected:
  PaperStage() : mechanism_(test::paperStage()), config_(test::paperConfig()), model_(mechanism_, config_.parameters) {}

  double minFraction() const { return config_.design.limits.min_end_effector_energy_fraction; }

  double frequency(const std::vector<Mode>& modes, Motion motion) const {
    const Mode* m = lowestMode(modes, {motion}, minFraction());
    return m ? m->frequency : std::nan("");
  }

  double loadedFrequency(double payload) const {
    ModelParameters p = config_.parameters;
    p.payload_mass = payload;
    return frequency(StageModel(mechanism_, p).modes(), Motion::kX);
  }

  Mechanism mechanism_;
  ModelConfig config_;
  StageModel model_;
};

void expectRelative(double model, double paper, double tolerance, const char* what) {
  EXPECT_NEAR(model / paper, 1.0, tolerance) << what << ": model " << model << ", paper " << paper;
}
}  // namespace

TEST_F(PaperStage, hasFifteenBodiesInFourLimbs) {
  EXPECT_EQ(mechanism_.bodies().size(), 15u);
  EXPECT_EQ(mechanism_.inputs().size(), 2u);
  EXPECT_EQ(mechanism_.bodies()[mechanism_.endEffector()].name, "end_effector");
}

TEST_F(PaperStage, translationalOutputStiffnessIsTableII) {
  const Matrix6d k = model_.outputStiffness(mechanism_.endEffector());
  expectRelative(k(0, 0), 1.626e6, kTranslationalStiffnessTol, "k_x");
  expectRelative(k(1, 1), 1.626e6, kTranslationalStiffnessTol, "k_y");
}

TEST_F(PaperStage, thetaZOutputStiffnessIsTableII) {
  const Matrix6d k = model_.outputStiffness(mechanism_.endEffector());
  expectRelative(k(5, 5), 8.62e3, kThetaZStiffnessTol, "k_theta_z");
}

TEST_F(PaperStage, outOfPlaneOutputStiffnessIsTableIIWithin35Percent) {
  const Matrix6d k = model_.outputStiffness(mechanism_.endEffector());
  expectRelative(k(2, 2), 10.76e6, kOutOfPlaneStiffnessTol, "k_z");
  expectRelative(k(3, 3), 39.22e3, kOutOfPlaneStiffnessTol, "k_theta_x");
  expectRelative(k(4, 4), 39.22e3, kOutOfPlaneStiffnessTol, "k_theta_y");
}

TEST_F(PaperStage, directInputOutputComplianceIsEquation35) {
  const InputOutputCompliance io = model_.inputOutputCompliance();
  expectRelative(io.direct(0, 0), 6.06e-7, kDirectComplianceTol, "u_x/F_x");
  expectRelative(io.direct(1, 1), 6.06e-7, kDirectComplianceTol, "u_y/F_y");
}

TEST_F(PaperStage, crossTermsAndYawOfEquation35VanishToRoundOff) {
  const InputOutputCompliance io = model_.inputOutputCompliance();
  const double direct = io.direct(0, 0);
  EXPECT_LT(std::abs(io.direct(0, 1)), kRoundOff * direct);
  EXPECT_LT(std::abs(io.direct(1, 0)), kRoundOff * direct);
  // yaw per force, scaled by the stage's size (0.1 m) to compare with a displacement per force
  EXPECT_LT(std::abs(io.theta_z(0)) * 0.1, kRoundOff * direct);
  EXPECT_LT(std::abs(io.theta_z(1)) * 0.1, kRoundOff * direct);
  EXPECT_LT(std::abs(io.theta_z_per_equal_force) * 0.1, kRoundOff * direct);
}

TEST_F(PaperStage, loadedFrequenciesAreTableIVAnalyticalColumn) {
  expectRelative(loadedFrequency(2.0), 136.0, kLoaded2kgTol, "f @ 2 kg");
  expectRelative(loadedFrequency(5.0), 89.0, kLoaded5kgTol, "f @ 5 kg");
}

TEST_F(PaperStage, unloadedTranslationalFrequencyIsTableIIIWithin15Percent) {
  const std::vector<Mode> modes = model_.modes();
  expectRelative(frequency(modes, Motion::kX), 417.0, kUnloadedTranslationalTol, "f_x");
  expectRelative(frequency(modes, Motion::kY), 417.0, kUnloadedTranslationalTol, "f_y");
}

TEST_F(PaperStage, higherModesComeInThePapersOrderWithinAFactorOfTwo) {
  const std::vector<Mode> modes = model_.modes();
  const double fx = frequency(modes, Motion::kX), ftz = frequency(modes, Motion::kThetaZ);
  const double fz = frequency(modes, Motion::kZ), ftx = frequency(modes, Motion::kThetaX);
  const double fty = frequency(modes, Motion::kThetaY);
  EXPECT_LT(fx, ftz);
  EXPECT_LT(ftz, fz);
  EXPECT_LT(fz, ftx);
  EXPECT_NEAR(ftx / fty, 1.0, 1e-4);
  for (const auto& [model, paper, name] : {std::make_tuple(ftz, 848.0, "theta_z"), std::make_tuple(fz, 982.0, "z"),
                                           std::make_tuple(ftx, 1604.0, "theta_x")}) {
    EXPECT_LT(model, kHigherModeFactor * paper) << name;
    EXPECT_GT(model, paper / kHigherModeFactor) << name;
  }
}

TEST_F(PaperStage, eachStageModeIsClassifiedByTheEndEffectorsDominantMotion) {
  // The six stage modes are x, y, theta_z, z, theta_x, theta_y (each once), as in Table III.
  const std::vector<Mode> stage = stageModes(model_.modes(), minFraction());
  ASSERT_GE(stage.size(), 6u);
  int count[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < 6; ++i) {
    ++count[static_cast<int>(stage[i].dominant_motion)];
  }
  for (int c : count) {
    EXPECT_EQ(c, 1);
  }
}

TEST_F(PaperStage, shearTermsOfEquation19ChangeTheOutOfPlaneStiffness) {
  // Reported in the README: how much the l/(G b t) terms matter for this geometry.
  ModelParameters without = config_.parameters;
  without.shear = ShearTerms::kNeglected;
  const Matrix6d k_with = model_.outputStiffness(mechanism_.endEffector());
  const Matrix6d k_without = StageModel(mechanism_, without).outputStiffness(mechanism_.endEffector());
  // Shear only adds compliance, so every diagonal term can only grow without it.
  for (int i = 0; i < 6; ++i) {
    EXPECT_GE(k_without(i, i), k_with(i, i) * (1.0 - 1e-12)) << i;
  }
  std::printf("theta_x stiffness with/without shear: %.4g / %.4g (ratio %.3f); z: ratio %.3f\n", k_with(3, 3),
              k_without(3, 3), k_without(3, 3) / k_with(3, 3), k_without(2, 2) / k_with(2, 2));
}
