// Eq. (19) and the transforms of Eqs. (12)-(17) against hand-derived values.
#include <gtest/gtest.h>

#include "test_util.h"
#include "xystage_model/elastic.h"

using namespace xystage_model;

namespace {
constexpr double kRelTol = 1e-12;
}

TEST(HingeCompliance, matchesEquation19EntryByEntry) {
  // Given the paper's hinge (l = 12, b = 20, t = 0.8 mm) in Al 7075
  const HingeSection s = test::paperSection();
  const Material m = test::aluminium7075();
  const double E = 7.17e10, G = 7.17e10 / 2.66, l = 0.012, b = 0.020, t = 0.0008;
  // When the compliance is built
  const Matrix6d c = hingeCompliance(s, m);
  // Then every entry is the closed form of Eq. (19)
  EXPECT_NEAR(c(0, 0), l / (E * b * t), kRelTol * c(0, 0));
  EXPECT_NEAR(c(1, 1), 4 * l * l * l / (E * b * t * t * t) + l / (G * b * t), kRelTol * c(1, 1));
  EXPECT_NEAR(c(2, 2), 4 * l * l * l / (E * b * b * b * t) + l / (G * b * t), kRelTol * c(2, 2));
  EXPECT_NEAR(c(3, 3), 3 * l / (G * b * t * t * t), kRelTol * c(3, 3));
  EXPECT_NEAR(c(4, 4), 12 * l / (E * b * b * b * t), kRelTol * c(4, 4));
  EXPECT_NEAR(c(5, 5), 12 * l / (E * b * t * t * t), kRelTol * c(5, 5));
  EXPECT_NEAR(c(1, 5), 6 * l * l / (E * b * t * t * t), kRelTol * c(1, 5));
  EXPECT_NEAR(c(2, 4), -6 * l * l / (E * b * b * b * t), kRelTol * std::abs(c(2, 4)));
  EXPECT_DOUBLE_EQ(c(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(c(3, 4), 0.0);
}

TEST(HingeCompliance, guidedLeafStiffnessIsAboutPoint42NPerMicron) {
  // The hand value: one guided leaf at 12/20/0.8 mm is ~0.42 N/um: 1/(l^3/(E b t^3) + l/(G b t))
  // = 1/(2.3536e-6 + 2.782e-8) m/N (shear adds 1.2 %).
  const Matrix6d c = hingeCompliance(test::paperSection(), test::aluminium7075());
  const double guided = 1.0 / (c(1, 1) - c(1, 5) * c(1, 5) / c(5, 5));
  EXPECT_NEAR(guided, 0.41992e6, 0.00001e6);
}

TEST(HingeCompliance, neglectingShearRemovesOnlyTheShearTerms) {
  const HingeSection s = test::paperSection();
  const Material m = test::aluminium7075();
  const Matrix6d with = hingeCompliance(s, m, ShearTerms::kIncluded);
  const Matrix6d without = hingeCompliance(s, m, ShearTerms::kNeglected);
  const double shear = s.length / (m.shearModulus() * s.width * s.thickness);
  EXPECT_NEAR(with(1, 1) - without(1, 1), shear, 1e-9 * shear);
  EXPECT_NEAR(with(2, 2) - without(2, 2), shear, 1e-9 * shear);
  EXPECT_NEAR(with(3, 3), without(3, 3), 1e-15);
}

TEST(HingeStiffness, isTheInverseOfTheCompliance) {
  const HingeSection s = test::paperSection();
  const Material m = test::aluminium7075();
  const Matrix6d product = hingeStiffness(s, m) * hingeCompliance(s, m);
  EXPECT_TRUE(product.isIdentity(1e-9)) << product;
}

TEST(Transforms, rotationIsRxRyRzOfEquations13To16) {
  const Eigen::Vector3d a(0.3, -0.7, 1.1);
  Eigen::Matrix3d rx, ry, rz;
  rx << 1, 0, 0, 0, std::cos(a.x()), -std::sin(a.x()), 0, std::sin(a.x()), std::cos(a.x());
  ry << std::cos(a.y()), 0, std::sin(a.y()), 0, 1, 0, -std::sin(a.y()), 0, std::cos(a.y());
  rz << std::cos(a.z()), -std::sin(a.z()), 0, std::sin(a.z()), std::cos(a.z()), 0, 0, 0, 1;
  EXPECT_TRUE(rotationXYZ(a).isApprox(rx * ry * rz, 1e-14));
}

TEST(Transforms, crossMatrixIsTheCrossProduct) {
  const Eigen::Vector3d r(0.1, -0.2, 0.3), f(4.0, 5.0, -6.0);
  EXPECT_TRUE((crossMatrix(r) * f).isApprox(r.cross(f), 1e-14));
}

TEST(Transforms, screwTransformMovesAForceToAMoment) {
  // Given a force along y at r = (0.1, 0, 0) in unrotated axes
  Vector6d wrench = Vector6d::Zero();
  wrench(1) = 2.0;
  const Vector6d at_origin = screwTransform(Eigen::Vector3d(0.1, 0, 0), Eigen::Matrix3d::Identity()) * wrench;
  // Then at the origin it is the same force plus a z moment r x f = 0.2 N m
  EXPECT_NEAR(at_origin(1), 2.0, 1e-15);
  EXPECT_NEAR(at_origin(5), 0.2, 1e-15);
  // And its transpose maps a rotation at the origin to a translation at r (Eq. 18)
  Vector6d twist = Vector6d::Zero();
  twist(5) = 1e-3;
  const Vector6d at_r = screwTransform(Eigen::Vector3d(0.1, 0, 0), Eigen::Matrix3d::Identity()).transpose() * twist;
  EXPECT_NEAR(at_r(1), 1e-4, 1e-18);
}

TEST(Validation, rejectsNonPositiveOrNonFiniteDimensionsAndMaterial) {
  HingeSection s = test::paperSection();
  s.thickness = -0.001;
  EXPECT_THROW(s.validate(), std::invalid_argument);
  s = test::paperSection();
  s.length = std::nan("");
  EXPECT_THROW(s.validate(), std::invalid_argument);
  Material m = test::aluminium7075();
  m.poisson_ratio = 0.6;
  EXPECT_THROW(m.validate(), std::invalid_argument);
  m = test::aluminium7075();
  m.youngs_modulus = 0.0;
  EXPECT_THROW(m.validate(), std::invalid_argument);
}
