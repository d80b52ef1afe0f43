#include "xystage_driver/specimen.h"

#include <cmath>

#include "xystage_params/config_error.h"

namespace xystage_driver {

using xystage_params::element;
using xystage_params::require;

namespace {
bool finite(double v) {
  return std::isfinite(v);
}
}  // namespace

void SpecimenConfig::validate() const {
  require(kind == "grating" || kind == "checkerboard" || kind == "emitters" || kind == "image", "kind",
          "must be 'grating', 'checkerboard', 'emitters' or 'image', got '" + kind + "'");
  require(finite(origin[0]) && finite(origin[1]), "origin", "must be finite (m)");
  require(contrast >= 0.0 && contrast <= 1.0, "contrast", "must be in [0, 1] (Michelson contrast)");
  if (kind == "grating") {
    require(finite(grating.pitch) && grating.pitch > 0.0, "grating.pitch", "must be > 0 m");
    require(grating.duty > 0.0 && grating.duty < 1.0, "grating.duty", "must be in (0, 1)");
    require(finite(grating.angle), "grating.angle", "must be finite (rad)");
  } else if (kind == "checkerboard") {
    require(finite(checkerboard.square) && checkerboard.square > 0.0, "checkerboard.square", "must be > 0 m");
    require(finite(checkerboard.angle), "checkerboard.angle", "must be finite (rad)");
  } else if (kind == "image") {
    require(!image.file.empty(), "image.file", "must name a PNG file");
    require(finite(image.pixel_size) && image.pixel_size > 0.0, "image.pixel_size", "must be > 0 m");
  } else {
    const std::size_t n = emitters.positions.size();
    require(n >= 2 && n % 2 == 0, "emitters.positions", "must list x, y pairs (m), at least one");
    require(n / 2 <= static_cast<std::size_t>(kMaxEmitters), "emitters.positions",
            "must list at most " + std::to_string(kMaxEmitters) + " emitters, got " + std::to_string(n / 2));
    for (std::size_t i = 0; i < n; ++i) {
      require(finite(emitters.positions[i]), element("emitters.positions", static_cast<int>(i)), "must be finite (m)");
    }
    require(finite(emitters.sigma) && emitters.sigma > 0.0, "emitters.sigma", "must be > 0 m");
  }
}

TwoLevelPattern::TwoLevelPattern(const std::array<double, 2>& origin, double angle, double contrast)
    : origin_(origin),
      bright_(0.5 * (1.0 + contrast)),
      dark_(0.5 * (1.0 - contrast)),
      cos_(std::cos(angle)),
      sin_(std::sin(angle)) {}

LineGrating::LineGrating(const LineGratingConfig& config, const std::array<double, 2>& origin, double contrast)
    : TwoLevelPattern(origin, config.angle, contrast), config_(config) {}

double LineGrating::at(double x, double y) const noexcept {
  const double u = inFrame(x, y)[0] / config_.pitch;
  const double phase = u - std::floor(u);  // [0, 1) within a period
  return level(phase < config_.duty);
}

Checkerboard::Checkerboard(const CheckerboardConfig& config, const std::array<double, 2>& origin, double contrast)
    : TwoLevelPattern(origin, config.angle, contrast), config_(config) {}

double Checkerboard::at(double x, double y) const noexcept {
  const std::array<double, 2> p = inFrame(x, y);
  const double u = std::floor(p[0] / config_.square);
  const double v = std::floor(p[1] / config_.square);
  return level(std::fmod(std::fabs(u + v), 2.0) < 0.5);
}

PointEmitters::PointEmitters(const PointEmittersConfig& config, const std::array<double, 2>& origin, double contrast)
    : dark_(0.5 * (1.0 - contrast)),
      peak_(contrast),
      inv_two_sigma2_(1.0 / (2.0 * config.sigma * config.sigma)),
      cutoff2_(64.0 * config.sigma * config.sigma) {  // beyond 8 sigma a spot adds < 1.3e-14
  for (std::size_t i = 0; i + 1 < config.positions.size(); i += 2) {
    centres_.push_back({origin[0] + config.positions[i], origin[1] + config.positions[i + 1]});
  }
}

double PointEmitters::at(double x, double y) const noexcept {
  double f = dark_;
  for (const auto& c : centres_) {
    const double r2 = (x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]);
    if (r2 < cutoff2_) f += peak_ * std::exp(-r2 * inv_two_sigma2_);
  }
  return f;
}

ImageSpecimen::ImageSpecimen(const ImageSpecimenConfig& config, const std::array<double, 2>& origin, double contrast)
    : origin_(origin), inv_pixel_(1.0 / config.pixel_size), dark_(0.5 * (1.0 - contrast)), contrast_(contrast) {
  try {
    grey_ = readGreyPng(config.file, &width_, &height_);
  } catch (const std::exception& e) {
    throw xystage_params::ConfigError("image.file", e.what());
  }
}

double ImageSpecimen::at(double x, double y) const noexcept {
  const double column = std::floor((x - origin_[0]) * inv_pixel_);
  const double from_bottom = std::floor((y - origin_[1]) * inv_pixel_);
  if (!(column >= 0.0 && column < width_ && from_bottom >= 0.0 && from_bottom < height_)) return dark_;
  const int row = height_ - 1 - static_cast<int>(from_bottom);
  return dark_ + contrast_ * grey_[static_cast<std::size_t>(row) * width_ + static_cast<int>(column)];
}

std::unique_ptr<Specimen> makeSpecimen(const SpecimenConfig& config) {
  config.validate();
  if (config.kind == "image") return std::make_unique<ImageSpecimen>(config.image, config.origin, config.contrast);
  if (config.kind == "grating") return std::make_unique<LineGrating>(config.grating, config.origin, config.contrast);
  if (config.kind == "checkerboard") {
    return std::make_unique<Checkerboard>(config.checkerboard, config.origin, config.contrast);
  }
  return std::make_unique<PointEmitters>(config.emitters, config.origin, config.contrast);
}

}  // namespace xystage_driver
