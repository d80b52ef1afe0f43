// The clamped cubic spline a timed PATH is resampled on (zero slope at both ends): path_trajectory.h.
#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "xystage_control/trajectory/path_trajectory.h"

namespace xystage_control {

ClampedCubicSpline::ClampedCubicSpline(std::vector<double> t, std::vector<double> v)
    : t_(std::move(t)), v_(std::move(v)), m_(t_.size(), 0.0) {
  const std::size_t n = t_.size();
  if (n < 2) return;
  // Tridiagonal system for the knots' second derivatives (Thomas algorithm); zero slope at both ends.
  std::vector<double> diag(n), upper(n), rhs(n);
  auto h = [&](std::size_t i) { return t_[i + 1] - t_[i]; };
  auto slope = [&](std::size_t i) { return (v_[i + 1] - v_[i]) / h(i); };
  diag[0] = 2.0 * h(0);
  upper[0] = h(0);
  rhs[0] = 6.0 * slope(0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double lower = h(i - 1);
    diag[i] = 2.0 * (h(i - 1) + h(i));
    upper[i] = h(i);
    rhs[i] = 6.0 * (slope(i) - slope(i - 1));
    const double w = lower / diag[i - 1];
    diag[i] -= w * upper[i - 1];
    rhs[i] -= w * rhs[i - 1];
  }
  const double lower = h(n - 2);
  diag[n - 1] = 2.0 * h(n - 2);
  rhs[n - 1] = -6.0 * slope(n - 2);
  const double w = lower / diag[n - 2];
  diag[n - 1] -= w * upper[n - 2];
  rhs[n - 1] -= w * rhs[n - 2];
  m_[n - 1] = rhs[n - 1] / diag[n - 1];
  for (std::size_t i = n - 1; i-- > 0;) m_[i] = (rhs[i] - upper[i] * m_[i + 1]) / diag[i];
}

std::size_t ClampedCubicSpline::segment(double t) const {
  if (t_.size() < 2) return 0;
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t i = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
  return std::min(i, t_.size() - 2);
}

double ClampedCubicSpline::operator()(double t) const {
  if (t_.size() < 2) return v_.empty() ? 0.0 : v_[0];
  const std::size_t i = segment(t);
  const double h = t_[i + 1] - t_[i];
  const double a = (t_[i + 1] - t) / h, b = (t - t_[i]) / h;
  return a * v_[i] + b * v_[i + 1] + ((a * a * a - a) * m_[i] + (b * b * b - b) * m_[i + 1]) * h * h / 6.0;
}

}  // namespace xystage_control
