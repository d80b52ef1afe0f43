#include "xystage_model/elastic.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "xystage_params/config_error.h"

namespace xystage_model {
namespace {
void requirePositive(double value, const char* field, const char* unit) {
  xystage_params::require(std::isfinite(value) && value > 0.0, field,
                          std::string("must be finite and > 0 ") + unit + " (got " + std::to_string(value) + ")");
}
}  // namespace

void Material::validate() const {
  requirePositive(youngs_modulus, "youngs_modulus", "Pa");
  requirePositive(density, "density", "kg/m^3");
  requirePositive(yield_strength, "yield_strength", "Pa");
  xystage_params::require(std::isfinite(poisson_ratio) && poisson_ratio > -1.0 && poisson_ratio < 0.5, "poisson_ratio",
                          "must lie in (-1, 0.5) (got " + std::to_string(poisson_ratio) + ")");
}

void HingeSection::validate() const {
  requirePositive(length, "hinge_length", "m");
  requirePositive(width, "hinge_width", "m");
  requirePositive(thickness, "hinge_thickness", "m");
}

Matrix6d hingeCompliance(const HingeSection& s, const Material& m, ShearTerms shear) {
  const double l = s.length, b = s.width, t = s.thickness;
  const double E = m.youngs_modulus, G = m.shearModulus();
  const double shear_term = shear == ShearTerms::kIncluded ? l / (G * b * t) : 0.0;
  Matrix6d c = Matrix6d::Zero();
  c(0, 0) = l / (E * b * t);
  c(1, 1) = 4.0 * l * l * l / (E * b * t * t * t) + shear_term;
  c(1, 5) = c(5, 1) = 6.0 * l * l / (E * b * t * t * t);
  c(2, 2) = 4.0 * l * l * l / (E * b * b * b * t) + shear_term;
  c(2, 4) = c(4, 2) = -6.0 * l * l / (E * b * b * b * t);
  c(3, 3) = 3.0 * l / (G * b * t * t * t);
  c(4, 4) = 12.0 * l / (E * b * b * b * t);
  c(5, 5) = 12.0 * l / (E * b * t * t * t);
  return c;
}

Matrix6d hingeStiffness(const HingeSection& s, const Material& m, ShearTerms shear) {
  return hingeCompliance(s, m, shear).llt().solve(Matrix6d::Identity());
}

Eigen::Matrix3d rotationXYZ(const Eigen::Vector3d& a) {
  return (Eigen::AngleAxisd(a.x(), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(a.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(a.z(), Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::Matrix3d crossMatrix(const Eigen::Vector3d& r) {
  Eigen::Matrix3d c;
  c << 0.0, -r.z(), r.y(), r.z(), 0.0, -r.x(), -r.y(), r.x(), 0.0;
  return c;
}

Matrix6d screwTransform(const Eigen::Vector3d& r, const Eigen::Matrix3d& rotation) {
  Matrix6d shift = Matrix6d::Identity();
  shift.block<3, 3>(3, 0) = crossMatrix(r);
  return shift * blockRotation(rotation);
}

Matrix6d blockRotation(const Eigen::Matrix3d& rotation) {
  Matrix6d r = Matrix6d::Zero();
  r.block<3, 3>(0, 0) = rotation;
  r.block<3, 3>(3, 3) = rotation;
  return r;
}

}  // namespace xystage_model
