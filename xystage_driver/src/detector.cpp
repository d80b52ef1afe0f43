#include "xystage_driver/detector.h"

#include <algorithm>
#include <cmath>

#include "xystage_params/config_error.h"

namespace xystage_driver {

using xystage_params::nested;
using xystage_params::require;
using xystage_params::requireRelated;

void DetectorConfig::validate() const {
  require(std::isfinite(gain), "gain", "must be finite (V per unit of the field)");
  require(std::isfinite(offset), "offset", "must be finite (V)");
  require(std::isfinite(noise_rms) && noise_rms >= 0.0, "noise_rms", "must be >= 0 V");
  require(std::isfinite(bandwidth) && bandwidth >= 0.0, "bandwidth", "must be >= 0 Hz (0 = unlimited)");
  requireRelated(std::isfinite(output_min) && std::isfinite(output_max) && output_max > output_min,
                 {"output_max", "output_min"}, "must be [min, max] with max > min (V)");
  nested("specimen.", [&] { specimen.validate(); });
}

Detector::Detector(const DetectorConfig& config, double sample_period, std::uint64_t seed)
    : config_(config), seed_(seed), random_(seed) {
  config_.validate();
  require(std::isfinite(sample_period) && sample_period > 0.0, "sample_period", "must be > 0 s");
  nested("specimen.", [&] { specimen_ = makeSpecimen(config_.specimen); });  // an image file is read here
  pole_ = config_.bandwidth > 0.0 ? std::exp(-2.0 * M_PI * config_.bandwidth * sample_period) : 0.0;
  reset({0.0, 0.0});
}

void Detector::reset(const AxisArray& true_position) noexcept {
  random_.seed(seed_);
  normal_.reset();
  state_ = input(true_position);
}

void Detector::advance(const AxisArray& true_position) noexcept {
  state_ = pole_ * state_ + (1.0 - pole_) * input(true_position);
}

double Detector::read(const AxisArray& true_position) noexcept {
  advance(true_position);
  double v = state_;
  if (config_.noise_rms > 0.0) v += config_.noise_rms * normal_(random_);
  return std::clamp(v, config_.output_min, config_.output_max);
}

}  // namespace xystage_driver
