// Closed-form checks that do not depend on the reconstructed stage: a cantilever hinge, a parallel pair
// of hinges, a mass on a hinge, rigid motions of the whole mechanism, symmetry, free-body modes.
#include <cmath>

#include <gtest/gtest.h>

#include "test_util.h"
#include "xystage_model/stage_model.h"

using namespace xystage_model;

namespace {
constexpr double kRelTol = 1e-9;

Hinge groundHinge(const std::string& name, const Eigen::Vector3d& root, const Eigen::Vector3d& angles, int to) {
  Hinge h;
  h.name = name;
  h.from = Hinge::kGround;
  h.to = to;
  h.root = root;
  h.orientation = rotationXYZ(angles);
  return h;
}

// One body fixed to the free end of one ground hinge, its centre of mass at the hinge tip.
Mechanism cantilever(const Eigen::Vector3d& root, const Eigen::Vector3d& angles, double l) {
  const Hinge h = groundHinge("leaf", root, angles, 0);
  Body tip{"tip", {test::block(h.tip(l), 0.004, 0.004)}};
  return Mechanism({tip}, {h}, 0, {});
}

double relativeError(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}
}  // namespace

TEST(ClosedForm, cantileverTipComplianceIsEquation19) {
  // Given one hinge from the ground in a skew pose, and a body at its tip
  const ModelParameters p = test::paperParameters();
  const Eigen::Vector3d angles(0.4, -0.3, 2.1);
  const Mechanism mech = cantilever(Eigen::Vector3d(0.03, -0.02, 0.01), angles, p.section.length);
  // When the body's compliance is computed through the assembled K
  const StageModel model(mech, p);
  const Matrix6d c = model.bodyCompliance(0);
  // Then it is Eq. (19) rotated into the base axes: T C0 T^T
  const Matrix6d t = blockRotation(rotationXYZ(angles));
  const Matrix6d expected = t * hingeCompliance(p.section, p.material) * t.transpose();
  EXPECT_LT((c - expected).norm(), kRelTol * expected.norm()) << c << "\n\n" << expected;
}

TEST(ClosedForm, parallelPairHasTheGuidedBeamStiffness) {
  // Given two parallel leaves along x at y = +-d from the ground to one body (a parallelogram)
  const ModelParameters p = test::paperParameters();
  const double l = p.section.length, d = 0.010;
  const double E = p.material.youngs_modulus, G = p.material.shearModulus();
  const double b = p.section.width, t = p.section.thickness;
  std::vector<Hinge> hinges{groundHinge("upper", Eigen::Vector3d(0, d, 0), Eigen::Vector3d::Zero(), 0),
                            groundHinge("lower", Eigen::Vector3d(0, -d, 0), Eigen::Vector3d::Zero(), 0)};
  const Mechanism mech({Body{"stage", {test::block(Eigen::Vector3d(l, 0, 0), 0.004, 0.030)}}}, hinges, 0, {});
  // When its stiffness and compliance are computed
  const StageModel model(mech, p);
  const double k_guided = model.outputStiffness(0)(1, 1);     // diagonal term: the body's rotation held
  const double k_free = 1.0 / model.bodyCompliance(0)(1, 1);  // the body's rotation free
  // Then the diagonal term is the guided-beam value 2 / (l^3/(E b t^3) + l/(G b t))
  const double guided = 2.0 / (l * l * l / (E * b * t * t * t) + l / (G * b * t));
  EXPECT_LT(relativeError(k_guided, guided), kRelTol);
  // And with the rotation free the pair's finite axial stiffness k_ax d^2 lets it tilt: the closed form
  // 2 k_yy - 2 k_yt^2 / (k_tt + k_ax d^2) of one leaf's (y, theta_z) stiffness, a 0.16 % softening here
  const Matrix6d c0 = hingeCompliance(p.section, p.material);
  const double det = c0(1, 1) * c0(5, 5) - c0(1, 5) * c0(1, 5);
  const double kyy = c0(5, 5) / det, kyt = -c0(1, 5) / det, ktt = c0(1, 1) / det, kax = 1.0 / c0(0, 0);
  const double exact = 2.0 * kyy - 2.0 * kyt * kyt / (ktt + kax * d * d);
  EXPECT_LT(relativeError(k_free, exact), kRelTol);
  EXPECT_NEAR(k_free / guided, 1.0 - t * t / (4.0 * (t * t / 3.0 + d * d)), 2e-5);
}

TEST(ClosedForm, massOnAHingeVibratesAtSqrtKOverMOverTwoPi) {
  // Given a block on the tip of one hinge, centred on the hinge axis
  const ModelParameters p = test::paperParameters();
  const Mechanism mech = cantilever(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), p.section.length);
  const StageModel model(mech, p);
  const MassProperties& body = model.bodies()[0];
  // When its modes are computed
  const std::vector<Mode> modes = model.modes();
  // Then the axial mode is sqrt(k_axial / m) / 2 pi and the torsion mode sqrt(k_torsion / J_xx) / 2 pi
  const Matrix6d c0 = hingeCompliance(p.section, p.material);
  const double f_axial = std::sqrt(1.0 / c0(0, 0) / body.mass) / (2 * M_PI);
  const double f_torsion = std::sqrt(1.0 / c0(3, 3) / body.inertia(0, 0)) / (2 * M_PI);
  const Mode* axial = lowestMode(modes, {Motion::kX}, 0.0);
  const Mode* torsion = lowestMode(modes, {Motion::kThetaX}, 0.0);
  ASSERT_NE(axial, nullptr);
  ASSERT_NE(torsion, nullptr);
  EXPECT_LT(relativeError(axial->frequency, f_axial), kRelTol);
  EXPECT_LT(relativeError(torsion->frequency, f_torsion), kRelTol);
  EXPECT_NEAR(axial->end_effector_energy_fraction, 1.0, 1e-9);
}

TEST(ClosedForm, resultsAreInvariantUnderARigidMotionOfTheWholeMechanism) {
  // Given the reconstructed stage and a copy rotated and shifted in space
  const Mechanism stage = test::paperStage();
  const Eigen::Matrix3d r = rotationXYZ(Eigen::Vector3d(0.7, -1.2, 0.4));
  const Mechanism moved = stage.transformed(r, Eigen::Vector3d(0.3, -0.1, 0.2));
  const ModelParameters p = test::paperParameters();
  const StageModel a(stage, p), b(moved, p);
  // Then the frequencies are the same
  const Eigen::VectorXd fa = a.naturalFrequencies(), fb = b.naturalFrequencies();
  ASSERT_EQ(fa.size(), fb.size());
  for (int i = 0; i < fa.size(); ++i) {
    EXPECT_LT(relativeError(fb(i), fa(i)), 1e-8) << "mode " << i;
  }
  // And the end-effector's output stiffness is the rotated one
  const Matrix6d t = blockRotation(r);
  const Matrix6d expected = t * a.outputStiffness(stage.endEffector()) * t.transpose();
  const Matrix6d got = b.outputStiffness(moved.endEffector());
  EXPECT_LT((got - expected).norm(), 1e-7 * expected.norm());
}

TEST(ClosedForm, stiffnessAndMassMatricesAreSymmetricAndPositiveDefinite) {
  const StageModel model(test::paperStage(), test::paperParameters());
  const Eigen::MatrixXd& k = model.stiffness();
  const Eigen::MatrixXd& m = model.mass();
  EXPECT_LT((k - k.transpose()).norm(), 1e-12 * k.norm());
  EXPECT_LT((m - m.transpose()).norm(), 1e-15 * m.norm());
  EXPECT_TRUE(model.isGrounded());
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(m).info(), Eigen::Success);
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(k).info(), Eigen::Success);
}

TEST(ClosedForm, staticsSolvesKqEqualsQ) {
  const StageModel model(test::paperStage(), test::paperParameters());
  Eigen::VectorXd load = Eigen::VectorXd::Zero(model.stiffness().rows());
  load(0) = 3.0;
  load(6 * 14 + 2) = -50.0;  // a vertical load on the end-effector
  const Eigen::VectorXd q = model.statics(load);
  EXPECT_LT((model.stiffness() * q - load).norm(), 1e-9 * load.norm());
}

TEST(ClosedForm, freeingTheBaseGivesSixRigidBodyModes) {
  // Given the stage with its ground replaced by a free base body
  Box base = test::block(Eigen::Vector3d::Zero(), 0.25, 0.25);
  const Mechanism free = test::paperStage().withFreedBase(base);
  const StageModel model(free, test::paperParameters());
  // Then K is singular, there are exactly six zero-frequency modes, and the seventh is elastic
  EXPECT_FALSE(model.isGrounded());
  EXPECT_THROW(model.bodyCompliance(0), std::logic_error);
  const std::vector<Mode> modes = model.modes();
  for (int i = 0; i < 6; ++i) {
    EXPECT_LT(modes[i].frequency, 0.5) << "mode " << i;
  }
  EXPECT_GT(modes[6].frequency, 50.0);
}

TEST(ClosedForm, degenerateXYPairIsSplitIntoAnXAndAYMode) {
  // Given a square block held by four identical leaves, one on each side (four-fold symmetric: the x and
  // y modes are exactly degenerate and the eigensolver may return any mix of them)
  const ModelParameters p = test::paperParameters();
  const double half = 0.01, l = p.section.length;
  std::vector<Hinge> hinges;
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2;
    const Eigen::Vector3d outward(std::cos(a), std::sin(a), 0.0);
    hinges.push_back(groundHinge("leaf" + std::to_string(k), (half + l) * outward, Eigen::Vector3d(0, 0, a + M_PI), 0));
  }
  const Mechanism mech({Body{"block", {test::block(Eigen::Vector3d::Zero(), 2 * half, 2 * half)}}}, hinges, 0, {});
  // When the modes are computed
  const std::vector<Mode> modes = StageModel(mech, p).modes();
  const Mode* x = lowestMode(modes, {Motion::kX}, 0.0);
  const Mode* y = lowestMode(modes, {Motion::kY}, 0.0);
  ASSERT_NE(x, nullptr);
  ASSERT_NE(y, nullptr);
  // Then one is a pure x and one a pure y translation at the same frequency
  EXPECT_NEAR(x->frequency / y->frequency, 1.0, 1e-9);
  EXPECT_LT(std::abs(x->end_effector_shape(1)), 1e-6 * std::abs(x->end_effector_shape(0)));
  EXPECT_LT(std::abs(y->end_effector_shape(0)), 1e-6 * std::abs(y->end_effector_shape(1)));
}

TEST(Mechanism, rejectsInconsistentTopology) {
  const Body block{"block", {test::block(Eigen::Vector3d::Zero(), 0.01, 0.01)}};
  Hinge self_loop = groundHinge("loop", Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0);
  self_loop.from = 0;
  EXPECT_THROW(Mechanism({block}, {self_loop}, 0, {}), std::invalid_argument);
  const Hinge dangling = groundHinge("dangling", Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 3);
  EXPECT_THROW(Mechanism({block}, {dangling}, 0, {}), std::invalid_argument);
  EXPECT_THROW(Mechanism({block, block}, {}, 0, {}), std::invalid_argument);  // duplicate name
  EXPECT_THROW(Mechanism({block}, {}, 1, {}), std::invalid_argument);         // end effector out of range
  EXPECT_THROW(Mechanism({block}, {}, 0, {Input{0, Eigen::Vector3d::Zero()}}), std::invalid_argument);
}
