#include "xystage_driver/linear_plant.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

namespace xystage_driver {
namespace {

void requireFinite(const std::vector<double>& coefficients, const char* what) {
  for (double c : coefficients) {
    if (!std::isfinite(c))
      throw std::invalid_argument(std::string("TransferFunction: ") + what + " has a non-finite coefficient");
  }
}

std::complex<double> polyval(const std::vector<double>& p, std::complex<double> s) {
  std::complex<double> value = 0.0;
  for (double c : p) value = value * s + c;
  return value;
}

}  // namespace

TransferFunction::TransferFunction(std::vector<double> numerator, std::vector<double> denominator)
    : numerator_(std::move(numerator)), denominator_(std::move(denominator)) {
  if (denominator_.empty()) throw std::invalid_argument("TransferFunction: empty denominator");
  if (numerator_.empty()) throw std::invalid_argument("TransferFunction: empty numerator");
  requireFinite(numerator_, "numerator");
  requireFinite(denominator_, "denominator");
  if (denominator_.front() == 0.0)
    throw std::invalid_argument("TransferFunction: leading denominator coefficient is zero");
  if (numerator_.size() > denominator_.size()) {
    throw std::invalid_argument("TransferFunction: improper (numerator degree " +
                                std::to_string(numerator_.size() - 1) + " > denominator degree " +
                                std::to_string(denominator_.size() - 1) + ")");
  }
  numerator_.insert(numerator_.begin(), denominator_.size() - numerator_.size(), 0.0);
}

std::complex<double> TransferFunction::evaluate(std::complex<double> s) const {
  return polyval(numerator_, s) / polyval(denominator_, s);
}

std::complex<double> TransferFunction::frequencyResponse(double frequency_hz) const {
  return evaluate(std::complex<double>(0.0, 2.0 * M_PI * frequency_hz));
}

double TransferFunction::dcGain() const {
  if (denominator_.back() == 0.0) throw std::domain_error("TransferFunction: pole at s = 0, no DC gain");
  return numerator_.back() / denominator_.back();
}

TransferFunction TransferFunction::paperGxx() {
  return TransferFunction({8.01, -5.932e5, 4.794e10, 1.307e15}, {1.0, 3.206e4, 4.279e9, 2.773e13, 3.518e14});
}

TransferFunction TransferFunction::paperGyy() {
  return TransferFunction({-522.1, 3.847e7, -1.976e12, 3.661e16}, {1.0, 4.749e4, 4.701e9, 6.341e13, 9.992e15});
}

DiscreteStateSpace::DiscreteStateSpace(Matrix a, Vector b, RowVector c, double d)
    : a_(std::move(a)), b_(std::move(b)), c_(std::move(c)), d_(d), x_(Vector::Zero(a_.rows())) {
  if (a_.rows() != a_.cols() || b_.size() != a_.rows() || c_.size() != a_.rows()) {
    throw std::invalid_argument("DiscreteStateSpace: inconsistent matrix sizes");
  }
}

DiscreteStateSpace DiscreteStateSpace::zeroOrderHold(const TransferFunction& tf, double period) {
  if (!(period > 0.0) || !std::isfinite(period)) throw std::invalid_argument("zeroOrderHold: period must be > 0 s");
  const int n = tf.order();
  if (n > kMaxPlantOrder) throw std::invalid_argument("zeroOrderHold: plant order above kMaxPlantOrder");
  const std::vector<double>& num = tf.numerator();
  const std::vector<double>& den = tf.denominator();
  const double lead = den.front();
  if (n == 0) return DiscreteStateSpace(Matrix(0, 0), Vector(0), RowVector(0), num[0] / lead);

  // Normalise s = w * sigma with w = |a_n|^(1/n): the monic coefficients become a_k / w^k, O(1) for a
  // plant whose poles are spread around w. Time is then measured in units of 1/w.
  const double a_n = std::abs(den[n] / lead);
  const double w = a_n > 0.0 ? std::pow(a_n, 1.0 / n) : 1.0;
  std::vector<double> a(n + 1), b(n + 1);  // a[k], b[k]: coefficient of sigma^(n-k), monic denominator
  for (int k = 0; k <= n; ++k) {
    const double scale = std::pow(w, -k) / lead;
    a[k] = den[k] * scale;
    b[k] = num[k] * scale;
  }
  // Controllable canonical form of (b0 sigma^n + ... + bn) / (sigma^n + a1 sigma^(n-1) + ... + an).
  Eigen::MatrixXd ac = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) ac(i, i + 1) = 1.0;
  for (int j = 0; j < n; ++j) ac(n - 1, j) = -a[n - j];
  Eigen::VectorXd bc = Eigen::VectorXd::Zero(n);
  bc(n - 1) = 1.0;
  Eigen::RowVectorXd cc(n);
  const double d = b[0];
  for (int j = 0; j < n; ++j) cc(j) = b[n - j] - a[n - j] * d;

  // ZOH: exp([[A B];[0 0]] * T) = [[Ad Bd];[0 1]], with T in normalised time.
  Eigen::MatrixXd augmented = Eigen::MatrixXd::Zero(n + 1, n + 1);
  augmented.topLeftCorner(n, n) = ac * (w * period);
  augmented.topRightCorner(n, 1) = bc * (w * period);
  const Eigen::MatrixXd phi = augmented.exp();
  Matrix ad = phi.topLeftCorner(n, n);
  Vector bd = phi.topRightCorner(n, 1);
  RowVector cd = cc;
  return DiscreteStateSpace(ad, bd, cd, d);
}

double DiscreteStateSpace::step(double u) noexcept {
  // Plain loops over the (at most kMaxPlantOrder) states: for these tiny sizes they are several times
  // faster than Eigen's general dynamic-size product, and allocate nothing.
  const int n = static_cast<int>(x_.size());
  double y = d_ * u;
  double next[kMaxPlantOrder];
  for (int i = 0; i < n; ++i) {
    y += c_(i) * x_(i);
    double acc = b_(i) * u;
    for (int j = 0; j < n; ++j) acc += a_(i, j) * x_(j);
    next[i] = acc;
  }
  for (int i = 0; i < n; ++i) x_(i) = next[i];
  return y;
}

void DiscreteStateSpace::setSteadyState(double u) {
  const int n = order();
  if (n == 0) return;
  const Eigen::MatrixXd i_minus_a = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd(a_);
  x_ = i_minus_a.partialPivLu().solve(Eigen::VectorXd(b_) * u);
}

double DiscreteStateSpace::dcGain() const {
  const int n = order();
  if (n == 0) return d_;
  const Eigen::MatrixXd i_minus_a = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd(a_);
  const Eigen::VectorXd x = i_minus_a.partialPivLu().solve(Eigen::VectorXd(b_));
  return Eigen::RowVectorXd(c_).dot(x) + d_;
}

}  // namespace xystage_driver
