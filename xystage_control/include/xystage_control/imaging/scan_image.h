// An image formed from a scan: detector values averaged into the pixels of a grid on the stage's XY plane, with
// a count per pixel so that an empty pixel is empty (NaN), not zero. Filled sample by sample on a non-real-time
// thread (the samples' drain), read whole or by the rows changed since the last read (to publish line by line).
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace xystage_control {

/// A rectangle of the XY plane cut into pixels. Row iy covers y in [origin[1] + iy dy, origin[1] + (iy + 1) dy):
/// row 0 is the lowest y; column ix likewise in x.
struct PixelGrid {
  static constexpr int kMaxPixels = 4096;  ///< per side
  std::array<double, 2> origin{0.0, 0.0};  ///< m, corner of pixel (0, 0)
  std::array<double, 2> size{1e-5, 1e-5};  ///< m, width (x) and height (y)
  std::array<int, 2> pixels{256, 256};     ///< columns (x) and rows (y)

  /// Throws std::invalid_argument naming the field ("pixels[1] must be 1 .. 4096, got 0").
  void validate() const;
  std::array<double, 2> pixelSize() const noexcept { return {size[0] / pixels[0], size[1] / pixels[1]}; }
  /// The pixel a point falls in; false outside the grid or for a non-finite point.
  bool pixelOf(double x, double y, int* ix, int* iy) const noexcept;
};

class ScanImage {
 public:
  explicit ScanImage(const PixelGrid& grid);  ///< validates the grid

  /// Add one sample; ignored (false) outside the grid or when any value is non-finite.
  bool add(double x, double y, double value) noexcept;

  const PixelGrid& grid() const noexcept { return grid_; }
  std::uint32_t count(int ix, int iy) const { return counts_[index(ix, iy)]; }
  /// Mean of the pixel's samples, NaN when none.
  double mean(int ix, int iy) const;
  /// Fraction of pixels with at least one sample.
  double filledFraction() const noexcept;
  /// (min, max) of the filled pixels' means; NaNs when none is filled.
  std::pair<double, double> valueRange() const;
  /// Means row by row (row 0 first), NaN where empty: the layout of a sensor_msgs/Image of 32FC1.
  std::vector<float> rows() const;
  const std::vector<std::uint32_t>& counts() const noexcept { return counts_; }

  /// Rows changed since the last call: [first, last], false when none (then first/last are untouched).
  bool takeChangedRows(int* first, int* last) noexcept;

 private:
  std::size_t index(int ix, int iy) const noexcept { return static_cast<std::size_t>(iy) * grid_.pixels[0] + ix; }

  PixelGrid grid_;
  std::vector<double> sums_;
  std::vector<std::uint32_t> counts_;
  int changed_first_ = -1, changed_last_ = -1;
};

/// Shift (m) of `retrace` against `trace` along the fast axis (0 = x: along rows; 1 = y: along columns): per line
/// across the fast axis, the peak of the cross-correlation of the two profiles (filled pixels only, mean removed),
/// refined by a parabola through the peak and its neighbours, within +-max_shift_pixels; the median over the lines
/// that have a peak. NaN when no line has one.
double traceRetraceShift(const ScanImage& trace, const ScanImage& retrace, int fast_axis, int max_shift_pixels = 16);

}  // namespace xystage_control
