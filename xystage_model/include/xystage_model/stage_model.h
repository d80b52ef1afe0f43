// One assembled design of a mechanism: statics (Eq. 10), compliances, condensed output stiffness
// (Table II), input-output compliance (Eq. 35) and modes (Eqs. 31-32). ROS-free, immutable after
// construction.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "xystage_model/mechanism.h"

namespace xystage_model {
/// The end-effector's dominant motion in a mode (largest share of its kinetic energy).
enum class Motion { kX = 0, kY, kZ, kThetaX, kThetaY, kThetaZ };
const char* motionName(Motion motion);
bool isRotation(Motion motion);

struct Mode {
  double frequency = 0.0;  ///< Hz, Eq. (32)
  Motion dominant_motion = Motion::kX;
  Vector6d end_effector_shape = Vector6d::Zero();  ///< mass-normalised over the whole mechanism
  double end_effector_energy_fraction = 0.0;       ///< end-effector's share of the mode's kinetic energy
  Eigen::VectorXd shape;                           ///< full mass-normalised mode shape, 6n
};

/// Eq. (35): end-effector [x y] per PZT input force [F1 F2] and its yaw for equal forces.
struct InputOutputCompliance {
  Eigen::Matrix2d direct = Eigen::Matrix2d::Zero();   ///< m/N, row = output x/y, column = input 1/2
  Eigen::Vector2d theta_z = Eigen::Vector2d::Zero();  ///< rad/N, end-effector yaw per input force
  double theta_z_per_equal_force = 0.0;               ///< rad/N, yaw for F1 = F2 = 1 N
};

class StageModel {
 public:
  /// Assembles K and M and factorises K. Throws std::invalid_argument for invalid parameters.
  StageModel(const Mechanism& mechanism, const ModelParameters& parameters);

  const Mechanism& mechanism() const { return mechanism_; }
  const ModelParameters& parameters() const { return parameters_; }
  const Eigen::MatrixXd& stiffness() const { return stiffness_; }
  const Eigen::MatrixXd& mass() const { return mass_; }
  const std::vector<MassProperties>& bodies() const { return bodies_; }
  /// False when K is singular (a free mechanism): statics and compliances then throw std::logic_error.
  bool isGrounded() const { return grounded_; }

  /// Eq. (10): q = K^-1 Q through the LDL^T factorisation of K.
  Eigen::VectorXd statics(const Eigen::VectorXd& load) const;
  /// 6-screw of one body taken from a full displacement vector.
  static Vector6d bodyDisplacement(const Eigen::VectorXd& q, int body) { return q.segment<6>(6 * body); }
  /// Relative displacement screw across a hinge at its tip, in the hinge frame (its local deflection).
  Vector6d hingeDeflection(const Eigen::VectorXd& q, int hinge) const;

  /// Compliance block of a body with every other body free: C_bb of K^-1.
  Matrix6d bodyCompliance(int body) const;
  /// Condensed output stiffness of a body (Table II): (C_bb)^-1.
  Matrix6d outputStiffness(int body) const;
  /// Compliance from the screw at body 'load_body' to the screw of body 'response_body'.
  Matrix6d transferCompliance(int response_body, int load_body) const;
  /// Eq. (35) for the mechanism's first two inputs. Throws std::logic_error with fewer than two.
  InputOutputCompliance inputOutputCompliance() const;
  /// Compliance along an input's own direction at its body (what the PZT pushes against), m/N.
  double inputCompliance(std::size_t input) const;

  /// The 6n natural frequencies of Eq. (32), Hz, ascending, straight from the eigensolver.
  Eigen::VectorXd naturalFrequencies() const;

  /// All 6n modes, lowest first (Eqs. 31-32), each classified by the end-effector's dominant motion.
  std::vector<Mode> modes() const;

 private:
  Mechanism mechanism_;
  ModelParameters parameters_;
  std::vector<MassProperties> bodies_;
  Eigen::MatrixXd stiffness_;
  Eigen::MatrixXd mass_;
  Eigen::LDLT<Eigen::MatrixXd> factorisation_;
  bool grounded_ = false;

  void requireGrounded() const;
};

/// Modes in which the end-effector carries at least 'min_energy_fraction' of the kinetic energy (the
/// stage's own modes, as opposed to local vibrations of one limb's bodies).
std::vector<Mode> stageModes(const std::vector<Mode>& modes, double min_energy_fraction);

/// Lowest stage mode whose dominant motion is one of 'motions'; nullptr when there is none.
const Mode* lowestMode(const std::vector<Mode>& modes, std::initializer_list<Motion> motions,
                       double min_energy_fraction);

}  // namespace xystage_model
