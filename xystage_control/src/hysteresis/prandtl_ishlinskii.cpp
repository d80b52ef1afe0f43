#include "xystage_control/hysteresis/prandtl_ishlinskii.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "xystage_params/config_error.h"

namespace xystage_control::hysteresis {

using xystage_params::element;
using xystage_params::require;
using xystage_params::requireRelated;

void HysteresisModel::validate() const {
  require(std::isfinite(gain) && gain > 0.0, "gain", "must be > 0 (effective V per V; the inverse needs it)");
  require(!thresholds.empty() && thresholds.size() <= static_cast<std::size_t>(PlaySum::kMaxPlays), "thresholds",
          "must hold 1.." + std::to_string(PlaySum::kMaxPlays) + " values (V)");
  requireRelated(weights.size() == thresholds.size(), {"weights", "thresholds"},
                 "must have as many weights (" + std::to_string(weights.size()) + ") as thresholds (" +
                     std::to_string(thresholds.size()) + ")");
  for (std::size_t i = 0; i < thresholds.size(); ++i) {
    require(std::isfinite(thresholds[i]) && thresholds[i] > 0.0, element("thresholds", static_cast<int>(i)), "must be > 0 V");
    if (i > 0) {
      requireRelated(thresholds[i] > thresholds[i - 1], {element("thresholds", static_cast<int>(i) - 1), element("thresholds", static_cast<int>(i))},
                     "thresholds must be strictly ascending");
    }
    require(std::isfinite(weights[i]) && weights[i] >= 0.0, element("weights", static_cast<int>(i)),
            "must be >= 0 (a negative play weight makes the model non-invertible)");
  }
  require(std::isfinite(offset), "offset", "must be a finite number of V");
  require(std::isfinite(input_min), "input_min", "must be a finite number of V");
  requireRelated(std::isfinite(input_max) && input_max > input_min, {"input_min", "input_max"},
                 "input_min must be < input_max (V)");
  require(std::isfinite(plant_dc_gain) && plant_dc_gain >= 0.0, "plant_dc_gain",
          "must be >= 0 m/V (0: not recorded)");
}

PlaySum::PlaySum(double linear, const std::vector<double>& thresholds, const std::vector<double>& weights,
                 double input_offset, double output_offset)
    : n_(static_cast<int>(thresholds.size())),
      linear_(linear),
      input_offset_(input_offset),
      output_offset_(output_offset) {
  if (thresholds.size() != weights.size() || thresholds.size() > static_cast<std::size_t>(kMaxPlays)) {
    throw std::invalid_argument("PlaySum: at most " + std::to_string(kMaxPlays) +
                                " plays, as many weights as thresholds");
  }
  for (int j = 0; j < n_; ++j) {
    if (!(thresholds[j] >= 0.0)) throw std::invalid_argument("PlaySum: thresholds must be >= 0");
    threshold_[j] = thresholds[j];
    weight_[j] = weights[j];
  }
}

double PlaySum::apply(double x) noexcept {
  const double d = x - input_offset_;
  double y = linear_ * d;
  for (int j = 0; j < n_; ++j) {
    const double z = std::max(d - threshold_[j], std::min(d + threshold_[j], state_[j]));
    state_[j] = z;
    y += weight_[j] * z;
  }
  return y + output_offset_;
}

double PlaySum::settle(double x) noexcept {
  const double d = x - input_offset_;
  for (int j = 0; j < n_; ++j) state_[j] = d;
  return apply(x);
}

PlaySum forwardOperator(const HysteresisModel& model) {
  model.validate();
  return PlaySum(model.gain, model.thresholds, model.weights, 0.0, model.offset);
}

PlaySum inverseOperator(const HysteresisModel& model) {
  model.validate();
  const std::size_t n = model.thresholds.size();
  std::vector<double> s(n), b(n);
  double previous = model.gain;  // W_{j-1}
  for (std::size_t j = 0; j < n; ++j) {
    double sj = model.gain * model.thresholds[j];
    for (std::size_t i = 0; i < j; ++i) sj += model.weights[i] * (model.thresholds[j] - model.thresholds[i]);
    const double wj = previous + model.weights[j];
    s[j] = sj;
    b[j] = 1.0 / wj - 1.0 / previous;
    previous = wj;
  }
  return PlaySum(1.0 / model.gain, s, b, model.offset, 0.0);
}

double loopWidth(const std::vector<double>& x, const std::vector<double>& y, std::size_t start, int bins) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < start + 2 || bins < 1) return 0.0;
  const auto [xlo, xhi] = std::minmax_element(x.begin() + start, x.begin() + n);
  const auto [ylo, yhi] = std::minmax_element(y.begin() + start, y.begin() + n);
  const double span = *xhi - *xlo, range = *yhi - *ylo;
  if (!(span > 0.0) || !(range > 0.0)) return 0.0;
  std::vector<double> sum[2] = {std::vector<double>(bins, 0.0), std::vector<double>(bins, 0.0)};
  std::vector<std::size_t> count[2] = {std::vector<std::size_t>(bins, 0), std::vector<std::size_t>(bins, 0)};
  int direction = 0;  // 0 ascending, 1 descending; a sample where x holds keeps the previous direction
  for (std::size_t k = start + 1; k < n; ++k) {
    if (x[k] > x[k - 1]) direction = 0;
    if (x[k] < x[k - 1]) direction = 1;
    const int bin = std::min(bins - 1, static_cast<int>((x[k] - *xlo) / span * bins));
    sum[direction][bin] += y[k];
    ++count[direction][bin];
  }
  double widest = 0.0;
  for (int i = 0; i < bins; ++i) {
    if (count[0][i] == 0 || count[1][i] == 0) continue;
    widest = std::max(widest, std::abs(sum[0][i] / count[0][i] - sum[1][i] / count[1][i]));
  }
  return widest / range;
}

}  // namespace xystage_control::hysteresis
