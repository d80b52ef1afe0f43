#include "xystage_model/stage_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace xystage_model {
namespace {
constexpr double kTwoPi = 2.0 * M_PI;
// Eigenvalues closer than this (relative) form one (nearly) degenerate cluster: the x/y and theta_x/theta_y
// pairs of the stage, split by ~1e-5 only because two limbs carry a decoupler block and two do not.
constexpr double kDegenerateRelativeGap = 1e-4;

Vector6d kineticShares(const Vector6d& shape, const Matrix6d& body_mass) {
  Vector6d shares;
  for (int i = 0; i < 6; ++i) {
    shares(i) = body_mass(i, i) * shape(i) * shape(i);
  }
  return shares;
}
}  // namespace

const char* motionName(Motion motion) {
  switch (motion) {
    case Motion::kX:
      return "x";
    case Motion::kY:
      return "y";
    case Motion::kZ:
      return "z";
    case Motion::kThetaX:
      return "theta_x";
    case Motion::kThetaY:
      return "theta_y";
    case Motion::kThetaZ:
      return "theta_z";
  }
  return "unknown";
}

bool isRotation(Motion motion) {
  return motion == Motion::kThetaX || motion == Motion::kThetaY || motion == Motion::kThetaZ;
}

StageModel::StageModel(const Mechanism& mechanism, const ModelParameters& parameters)
    : mechanism_(mechanism), parameters_(parameters) {
  parameters_.section.validate();
  parameters_.material.validate();
  if (!std::isfinite(parameters_.payload_mass) || parameters_.payload_mass < 0.0) {
    throw std::invalid_argument("payload_mass must be finite and >= 0");
  }
  bodies_ = bodyMassProperties(mechanism_, parameters_);
  stiffness_ = assembleStiffness(mechanism_, parameters_);
  mass_ = assembleMass(mechanism_, parameters_);
  factorisation_.compute(stiffness_);
  const Eigen::VectorXd pivots = factorisation_.vectorD();
  const double largest = pivots.cwiseAbs().maxCoeff();
  grounded_ = factorisation_.info() == Eigen::Success && pivots.minCoeff() > 1e-11 * largest;
}

void StageModel::requireGrounded() const {
  if (!grounded_) {
    throw std::logic_error("the stiffness matrix is singular (the mechanism is not grounded)");
  }
}

Eigen::VectorXd StageModel::statics(const Eigen::VectorXd& load) const {
  requireGrounded();
  if (load.size() != mechanism_.dof() || !load.allFinite()) {
    throw std::invalid_argument("load vector has the wrong size or non-finite entries");
  }
  return factorisation_.solve(load);
}

Vector6d StageModel::hingeDeflection(const Eigen::VectorXd& q, int index) const {
  const Hinge& h = mechanism_.hinges().at(index);
  const Eigen::Vector3d tip = h.tip(parameters_.section.length);
  Vector6d d = screwTransform(tip - bodies_[h.to].center, h.orientation).transpose() * bodyDisplacement(q, h.to);
  if (h.from != Hinge::kGround) {
    d -= screwTransform(tip - bodies_[h.from].center, h.orientation).transpose() * bodyDisplacement(q, h.from);
  }
  return d;
}

Matrix6d StageModel::transferCompliance(int response_body, int load_body) const {
  requireGrounded();
  Eigen::MatrixXd unit = Eigen::MatrixXd::Zero(mechanism_.dof(), 6);
  unit.block<6, 6>(6 * load_body, 0).setIdentity();
  const Eigen::MatrixXd q = factorisation_.solve(unit);
  return q.block<6, 6>(6 * response_body, 0);
}

Matrix6d StageModel::bodyCompliance(int body) const {
  const Matrix6d c = transferCompliance(body, body);
  return 0.5 * (c + c.transpose());
}

Matrix6d StageModel::outputStiffness(int body) const {
  const Matrix6d k = bodyCompliance(body).llt().solve(Matrix6d::Identity());
  return 0.5 * (k + k.transpose());
}

double StageModel::inputCompliance(std::size_t input) const {
  const Input& in = mechanism_.inputs().at(input);
  const Matrix6d c = bodyCompliance(in.body);
  return in.direction.dot(c.block<3, 3>(0, 0) * in.direction);
}

InputOutputCompliance StageModel::inputOutputCompliance() const {
  if (mechanism_.inputs().size() < 2) {
    throw std::logic_error("Eq. (35) needs two inputs");
  }
  InputOutputCompliance out;
  const int ee = mechanism_.endEffector();
  for (int k = 0; k < 2; ++k) {
    const Input& in = mechanism_.inputs()[k];
    Vector6d load = Vector6d::Zero();
    load.head<3>() = in.direction;
    const Vector6d response = transferCompliance(ee, in.body) * load;
    out.direct(0, k) = response(0);
    out.direct(1, k) = response(1);
    out.theta_z(k) = response(5);
  }
  out.theta_z_per_equal_force = out.theta_z.sum();
  return out;
}

Eigen::VectorXd StageModel::naturalFrequencies() const {
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> solver(stiffness_, mass_,
                                                                   Eigen::EigenvaluesOnly | Eigen::Ax_lBx);
  if (solver.info() != Eigen::Success) {
    throw std::runtime_error("generalised eigenproblem K x = lambda M x did not converge");
  }
  return solver.eigenvalues().cwiseMax(0.0).cwiseSqrt() / kTwoPi;
}

std::vector<Mode> StageModel::modes() const {
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> solver(stiffness_, mass_,
                                                                   Eigen::ComputeEigenvectors | Eigen::Ax_lBx);
  if (solver.info() != Eigen::Success) {
    throw std::runtime_error("generalised eigenproblem K x = lambda M x did not converge");
  }
  Eigen::VectorXd lambda = solver.eigenvalues();
  Eigen::MatrixXd shapes = solver.eigenvectors();  // M-orthonormal
  const int ee = mechanism_.endEffector();
  const Matrix6d ee_mass = mass_.block<6, 6>(6 * ee, 6 * ee);
  const double scale = std::max(lambda.cwiseAbs().maxCoeff(), 1e-300);

  // Within a degenerate cluster any orthonormal mix is a valid basis; pick the one that separates the
  // end-effector's motions (diagonalise a weighted end-effector energy form) so each mode is classifiable.
  // For a nearly degenerate cluster this mixes modes whose frequencies differ by < 1e-4 (relative); each
  // mixed mode's frequency is then its Rayleigh quotient.
  Matrix6d weights = Matrix6d::Zero();
  for (int i = 0; i < 6; ++i) {
    weights(i, i) = ee_mass(i, i) * (1.0 + i);
  }
  const int n = static_cast<int>(lambda.size());
  for (int start = 0; start < n;) {
    int end = start + 1;
    while (end < n && std::abs(lambda(end) - lambda(start)) <=
                          kDegenerateRelativeGap * std::max(std::abs(lambda(start)), 1e-6 * scale)) {
      ++end;
    }
    const int size = end - start;
    if (size > 1) {
      const Eigen::MatrixXd ee_part = shapes.block(6 * ee, start, 6, size);
      const Eigen::MatrixXd form = ee_part.transpose() * weights * ee_part;
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> mix(form);
      shapes.middleCols(start, size) = shapes.middleCols(start, size) * mix.eigenvectors();
      for (int i = start; i < end; ++i) {
        lambda(i) = shapes.col(i).dot(stiffness_ * shapes.col(i));
      }
    }
    start = end;
  }

  std::vector<Mode> out(n);
  for (int i = 0; i < n; ++i) {
    Mode& m = out[i];
    m.frequency = std::sqrt(std::max(lambda(i), 0.0)) / kTwoPi;
    m.shape = shapes.col(i);
    m.end_effector_shape = m.shape.segment<6>(6 * ee);
    const Vector6d shares = kineticShares(m.end_effector_shape, ee_mass);
    int dominant = 0;
    shares.maxCoeff(&dominant);
    m.dominant_motion = static_cast<Motion>(dominant);
    m.end_effector_energy_fraction = m.end_effector_shape.dot(ee_mass * m.end_effector_shape);
  }
  return out;
}

std::vector<Mode> stageModes(const std::vector<Mode>& modes, double min_energy_fraction) {
  std::vector<Mode> out;
  for (const Mode& m : modes) {
    if (m.end_effector_energy_fraction >= min_energy_fraction) {
      out.push_back(m);
    }
  }
  return out;
}

const Mode* lowestMode(const std::vector<Mode>& modes, std::initializer_list<Motion> motions,
                       double min_energy_fraction) {
  for (const Mode& m : modes) {
    if (m.end_effector_energy_fraction >= min_energy_fraction &&
        std::find(motions.begin(), motions.end(), m.dominant_motion) != motions.end()) {
      return &m;
    }
  }
  return nullptr;
}

}  // namespace xystage_model
