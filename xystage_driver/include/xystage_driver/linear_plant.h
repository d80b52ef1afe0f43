// Linear time-invariant plants: the identified transfer functions of Eqs. (37)-(38) and their exact
// zero-order-hold discretisation. Shared by the simulator (the "true" plant) and the controller (the
// nominal model it inverts and tunes against).
#pragma once

#include <complex>
#include <vector>

#include <Eigen/Core>

namespace xystage_driver {

/// Continuous-time SISO transfer function num(s)/den(s), coefficients highest power first (as printed
/// in the paper). Units are the caller's: for Eqs. (37)-(38) the paper gives um per V; the driver
/// scales the numerator by 1e-6 to get m per V.
class TransferFunction {
 public:
  /// Throws std::invalid_argument when den is empty, its leading coefficient is zero, any coefficient
  /// is not finite, or the function is improper (deg num > deg den).
  TransferFunction(std::vector<double> numerator, std::vector<double> denominator);

  std::complex<double> evaluate(std::complex<double> s) const;
  /// G(j 2 pi f).
  std::complex<double> frequencyResponse(double frequency_hz) const;
  /// G(0); throws std::domain_error for a pole at the origin.
  double dcGain() const;

  int order() const { return static_cast<int>(denominator_.size()) - 1; }
  const std::vector<double>& numerator() const { return numerator_; }
  const std::vector<double>& denominator() const { return denominator_; }

  /// Paper's identified X plant, Eq. (37), um/V.
  static TransferFunction paperGxx();
  /// Paper's identified Y plant, Eq. (38), um/V.
  static TransferFunction paperGyy();

 private:
  std::vector<double> numerator_;    // padded to the denominator's length, highest power first
  std::vector<double> denominator_;  // highest power first
};

/// Maximum plant order handled without heap allocation on the real-time path.
constexpr int kMaxPlantOrder = 8;

/// x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]. Storage has a fixed maximum size, so step()
/// never allocates.
class DiscreteStateSpace {
 public:
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxPlantOrder, kMaxPlantOrder>;
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxPlantOrder, 1>;
  using RowVector = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kMaxPlantOrder>;

  DiscreteStateSpace() = default;
  DiscreteStateSpace(Matrix a, Vector b, RowVector c, double d);

  /// Exact zero-order-hold discretisation of `tf` with sample period `period` (s). The realisation is
  /// computed in time normalised by the plant's natural frequency so that the matrix exponential is
  /// well conditioned even for coefficients as large as Eq. (37)'s 1e15.
  static DiscreteStateSpace zeroOrderHold(const TransferFunction& tf, double period);

  // ---- real-time safe ----
  /// Output for input u at this sample, then advance the state. No allocation.
  double step(double u) noexcept;
  /// Output this sample would give for input u, without advancing.
  double output(double u) const noexcept { return c_.dot(x_) + d_ * u; }
  void reset() noexcept { x_.setZero(); }
  /// Set the state to the equilibrium for constant input u (DC steady state).
  void setSteadyState(double u);

  int order() const { return static_cast<int>(x_.size()); }
  const Matrix& a() const { return a_; }
  const Vector& b() const { return b_; }
  const RowVector& c() const { return c_; }
  double d() const { return d_; }
  /// Discrete DC gain C (I - A)^-1 B + D.
  double dcGain() const;

 private:
  Matrix a_;
  Vector b_;
  RowVector c_;
  double d_ = 0.0;
  Vector x_;
};

}  // namespace xystage_driver
