// A specimen under the stage, for the simulator's detector: a field f(x, y) in stage coordinates (m),
// dimensionless, between a dark level (1 - contrast)/2 and a bright level (1 + contrast)/2 (so that `contrast` is
// the Michelson contrast). One class per shape; evaluation is real-time safe (no allocation, no throw). ROS-free.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace xystage_driver {

/// Parallel lines: bright for the first `duty` of each period along the grating vector (at `angle` from x).
struct LineGratingConfig {
  double pitch = 1.0e-6;  ///< m, period across the lines
  double duty = 0.5;      ///< bright fraction of a period, (0, 1)
  double angle = 0.0;     ///< rad, direction of the grating vector from the x axis (0: lines parallel to y)
};

/// Squares of side `square`, alternately bright and dark, the bright one at the origin; rotated by `angle`.
struct CheckerboardConfig {
  double square = 2.0e-6;  ///< m
  double angle = 0.0;      ///< rad
};

/// Point emitters imaged as Gaussian spots on the dark level; overlapping spots add.
struct PointEmittersConfig {
  std::vector<double> positions;  ///< m, x0, y0, x1, y1, ... relative to the specimen's origin
  double sigma = 2.0e-7;          ///< m, standard deviation of a spot (FWHM = 2.355 sigma)
};

/// A grey-scale PNG (8 or 16 bit; a colour file is read as its luminance), upright with y up: column i covers
/// x in origin + [i, i + 1) pixel_size, row 0 (the top) the highest y. Grey g in [0, 1] gives the field
/// (1 - contrast)/2 + contrast g; outside the image the dark level.
struct ImageSpecimenConfig {
  std::string file;            ///< absolute path (or relative to the driver's working directory)
  double pixel_size = 1.0e-7;  ///< m, side of one pixel on the specimen
};

struct SpecimenConfig {
  static constexpr int kMaxEmitters = 64;  ///< bounds the cost of one evaluation
  std::string kind = "grating";            ///< grating | checkerboard | emitters | image
  std::array<double, 2> origin{0.0, 0.0};  ///< m, the pattern's origin in stage coordinates
  double contrast = 1.0;                   ///< [0, 1]: levels (1 -+ contrast)/2
  LineGratingConfig grating;
  CheckerboardConfig checkerboard;
  PointEmittersConfig emitters;
  ImageSpecimenConfig image;

  /// Throws xystage_params::ConfigError naming the field ("grating.pitch"); only the chosen kind's part is checked.
  void validate() const;
};

class Specimen {
 public:
  virtual ~Specimen() = default;
  /// The field at stage position (x, y) in m. Real-time safe.
  virtual double at(double x, double y) const noexcept = 0;
};

/// A pattern of two levels drawn in its own frame: rotated by `angle` about `origin`. The part the binary shapes
/// share.
class TwoLevelPattern : public Specimen {
 protected:
  TwoLevelPattern(const std::array<double, 2>& origin, double angle, double contrast);
  /// Stage position (x, y), m, in the pattern's frame: {along, across} its rotated x axis, m.
  std::array<double, 2> inFrame(double x, double y) const noexcept {
    const double dx = x - origin_[0], dy = y - origin_[1];
    return {dx * cos_ + dy * sin_, -dx * sin_ + dy * cos_};
  }
  double level(bool bright) const noexcept { return bright ? bright_ : dark_; }

 private:
  std::array<double, 2> origin_;
  double bright_, dark_, cos_, sin_;
};

class LineGrating final : public TwoLevelPattern {
 public:
  LineGrating(const LineGratingConfig& config, const std::array<double, 2>& origin, double contrast);
  double at(double x, double y) const noexcept override;

 private:
  LineGratingConfig config_;
};

class Checkerboard final : public TwoLevelPattern {
 public:
  Checkerboard(const CheckerboardConfig& config, const std::array<double, 2>& origin, double contrast);
  double at(double x, double y) const noexcept override;

 private:
  CheckerboardConfig config_;
};

class PointEmitters final : public Specimen {
 public:
  PointEmitters(const PointEmittersConfig& config, const std::array<double, 2>& origin, double contrast);
  double at(double x, double y) const noexcept override;

 private:
  std::vector<std::array<double, 2>> centres_;  // m, stage coordinates
  double dark_, peak_, inv_two_sigma2_, cutoff2_;
};

class ImageSpecimen final : public Specimen {
 public:
  /// Reads the PNG; throws xystage_params::ConfigError naming "image.file" when it cannot.
  ImageSpecimen(const ImageSpecimenConfig& config, const std::array<double, 2>& origin, double contrast);
  double at(double x, double y) const noexcept override;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  std::vector<float> grey_;  // row-major, row 0 = top, in [0, 1]
  int width_ = 0, height_ = 0;
  std::array<double, 2> origin_;
  double inv_pixel_, dark_, contrast_;
};

/// A grey-scale image read from a PNG file: values in [0, 1], row-major with row 0 the top row. Throws
/// std::runtime_error with libpng's reason.
std::vector<float> readGreyPng(const std::string& file, int* width, int* height);

/// The shape `config.kind` names, validated (throws xystage_params::ConfigError).
std::unique_ptr<Specimen> makeSpecimen(const SpecimenConfig& config);

}  // namespace xystage_driver
