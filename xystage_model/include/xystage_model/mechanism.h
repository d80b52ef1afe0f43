// The compliant mechanism as data: rigid bodies built from boxes, leaf hinges joining body to body or
// body to ground at a pose, and the actuated input bodies. Assembles the global stiffness matrix by the
// observation method (Eqs. (6), (23), (28)) and the mass matrix (Eqs. (5), (8)). ROS-free.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "xystage_model/elastic.h"

namespace xystage_model {
/// A solid (or, with sign -1, a hole) rectangular box of a body, in the base frame.
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();           ///< m
  Eigen::Matrix3d orientation = Eigen::Matrix3d::Identity();  ///< box axes as columns
  Eigen::Vector3d size = Eigen::Vector3d::Zero();             ///< m, edge lengths along the box axes
  /// The box's third edge is the plate thickness, which equals the hinge width b of the design
  /// (monolithic stage cut from one plate); size.z() is then ignored.
  bool depth_is_hinge_width = true;
  double sign = 1.0;  ///< +1 solid, -1 hole cut out of the body's other boxes
};

/// Mass properties of a body about its centre of mass, in base-frame axes.
struct MassProperties {
  double mass = 0.0;                                  ///< kg
  Eigen::Vector3d center = Eigen::Vector3d::Zero();   ///< m, centre of mass = the body's reference point
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< kg m^2, about the centre of mass
};

struct Body {
  std::string name;
  std::vector<Box> boxes;
  /// Mass properties for a given plate thickness (= hinge width) and density.
  MassProperties massProperties(double plate_thickness, double density) const;
};

/// A leaf hinge. Its root end is clamped to body 'from' (or to the ground), its free end (the tip, at
/// root + l * x-axis) to body 'to'. Local axes as in Fig. 7 / Eq. (19): x along the leaf, y along t, z along b.
struct Hinge {
  static constexpr int kGround = -1;
  std::string name;
  int from = kGround;                                         ///< body index, or kGround
  int to = 0;                                                 ///< body index
  Eigen::Vector3d root = Eigen::Vector3d::Zero();             ///< m, base frame
  Eigen::Matrix3d orientation = Eigen::Matrix3d::Identity();  ///< hinge axes as columns (Eq. 13)

  Eigen::Vector3d tip(double length) const { return root + length * orientation.col(0); }
};

/// A PZT input: a force along 'direction' (unit, base frame) at a body's reference point.
struct Input {
  int body = 0;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
};

class Mechanism {
 public:
  Mechanism() = default;
  /// The geometry's rules: throws xystage_params::ConfigError (a std::invalid_argument) naming the field
  /// ("hinges[0].to") when the data is inconsistent (index out of range, duplicate or empty names, a body
  /// without boxes or a box without size, a hinge joining a body to itself, a zero input direction).
  Mechanism(std::vector<Body> bodies, std::vector<Hinge> hinges, int end_effector, std::vector<Input> inputs);

  const std::vector<Body>& bodies() const { return bodies_; }
  const std::vector<Hinge>& hinges() const { return hinges_; }
  const std::vector<Input>& inputs() const { return inputs_; }
  int endEffector() const { return end_effector_; }
  int dof() const { return 6 * static_cast<int>(bodies_.size()); }
  /// Index of the body with this name, or -1.
  int bodyIndex(const std::string& name) const;

  /// The same mechanism moved rigidly: x -> rotation * x + translation (for invariance checks).
  Mechanism transformed(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) const;
  /// The same mechanism with every ground hinge attached to a new free body instead (rigid-body modes).
  Mechanism withFreedBase(const Box& base_box) const;

 private:
  std::vector<Body> bodies_;
  std::vector<Hinge> hinges_;
  int end_effector_ = 0;
  std::vector<Input> inputs_;
};

/// A design point: hinge section (all hinges alike, Sec. IV.A), material and model options.
struct ModelParameters {
  HingeSection section;
  Material material;
  ShearTerms shear = ShearTerms::kIncluded;
  double payload_mass = 0.0;  ///< kg, point mass at the end-effector's reference point (Table IV)
};

/// Eqs. (6), (23), (28): global 6n x 6n stiffness; each body's coordinates are the screw of its
/// reference point (centre of mass) in base-frame axes.
Eigen::MatrixXd assembleStiffness(const Mechanism& mechanism, const ModelParameters& parameters);

/// Eqs. (5), (8) (with the full inertia tensor of each body about its centre of mass).
Eigen::MatrixXd assembleMass(const Mechanism& mechanism, const ModelParameters& parameters);

/// Reference points (centres of mass) of all bodies for a design.
std::vector<MassProperties> bodyMassProperties(const Mechanism& mechanism, const ModelParameters& parameters);

}  // namespace xystage_model
