// Elastic building blocks of the stiffness-matrix model (Sec. III of Lai, Gu & Zhu 2012):
// material, leaf-hinge section, the 6x6 hinge compliance of Eq. (19) and the screw transforms of
// Eqs. (12)-(17). ROS-free; SI units throughout.
#pragma once

#include <Eigen/Dense>

namespace xystage_model {
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// Isotropic linear-elastic material. G is derived from E and nu (G = E / (2 (1 + nu))).
struct Material {
  double youngs_modulus = 0.0;  ///< E, Pa
  double poisson_ratio = 0.0;   ///< nu, 1
  double density = 0.0;         ///< rho, kg/m^3
  double yield_strength = 0.0;  ///< sigma_Y, Pa

  double shearModulus() const { return youngs_modulus / (2.0 * (1.0 + poisson_ratio)); }
  /// Throws std::invalid_argument naming the offending field when a value is not physical.
  void validate() const;
};

/// Dimensions of one straight leaf hinge (Fig. 7): length l along the leaf, width b out of plane,
/// thickness t in the bending direction. Also the design variables of Sec. IV.A.
struct HingeSection {
  double length = 0.0;     ///< l, m
  double width = 0.0;      ///< b, m
  double thickness = 0.0;  ///< t, m
  /// Throws std::invalid_argument when a dimension is not finite or not > 0.
  void validate() const;
};

/// Whether the l/(G b t) shear terms of Eq. (19) are included (they are in the paper).
enum class ShearTerms { kIncluded, kNeglected };

/// Eq. (19): compliance of the free end of a leaf clamped at its other end, in the leaf frame
/// (x along the leaf from the clamp to the free end, y along the thickness t, z along the width b).
/// Rows/columns: x y z theta_x theta_y theta_z; units m/N, rad/(N m), m/(N m).
Matrix6d hingeCompliance(const HingeSection& section, const Material& material,
                         ShearTerms shear = ShearTerms::kIncluded);

/// K0 = (C0)^-1 of Eq. (19), computed by a Cholesky solve.
Matrix6d hingeStiffness(const HingeSection& section, const Material& material,
                        ShearTerms shear = ShearTerms::kIncluded);

/// Eqs. (13)-(16): R = Rx(theta_x) Ry(theta_y) Rz(theta_z).
Eigen::Matrix3d rotationXYZ(const Eigen::Vector3d& angles);

/// Eq. (17): the cross-product matrix C(r), C(r) f = r x f.
Eigen::Matrix3d crossMatrix(const Eigen::Vector3d& r);

/// Eq. (12): J = [I 0; C(r) I] diag(R, R). Maps a force screw [f; m] expressed in a frame with
/// orientation R at point O + r to the same screw expressed at O in the reference axes. Its transpose
/// maps a small displacement screw at O to the displacement screw of the frame at O + r (Eq. 11).
Matrix6d screwTransform(const Eigen::Vector3d& r, const Eigen::Matrix3d& rotation);

/// diag(R, R): re-expresses a 6-vector or (R6 R6^T) a 6x6 matrix in rotated axes (Eq. 30).
Matrix6d blockRotation(const Eigen::Matrix3d& rotation);

}  // namespace xystage_model
