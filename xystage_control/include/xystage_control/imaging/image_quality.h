// Figures of merit of a scan image against the truth, for a line grating: its pitch measured from the image (the
// spectrum's peak across the lines), its registration against the specimen rendered on the same pixel grid (the
// cross-correlation's peak), and that rendering. Not real-time safe (allocates); ROS-free.
#pragma once

#include <vector>

#include "xystage_control/imaging/scan_image.h"
#include "xystage_driver/specimen.h"

namespace xystage_control {

/// Values on a pixel grid, row by row as ScanImage::rows() (row 0 the lowest y), NaN where a pixel is empty.
struct GridImage {
  PixelGrid grid;
  std::vector<double> values;  ///< pixels[0] * pixels[1], in the detector's unit

  /// The means of a scan image.
  static GridImage of(const ScanImage& image);
  /// Throws std::invalid_argument naming the field (the grid's, or "values" of the wrong length).
  void validate() const;
  double at(int ix, int iy) const { return values[static_cast<std::size_t>(iy) * grid.pixels[0] + ix]; }
};

/// The mean over each pixel of `specimen`'s field, from supersample x supersample points spread evenly over it:
/// what a scan that visits the whole pixel bins there (the field's unit; the figures below ignore gain and offset).
/// Throws std::invalid_argument for a bad grid or a supersample outside 1 .. 64.
GridImage renderSpecimen(const xystage_driver::Specimen& specimen, const PixelGrid& grid, int supersample = 8);

/// The profile along `axis` (0 = x, 1 = y): per column (axis 0) or row (axis 1) the mean of its filled pixels, NaN
/// where none is filled. For a line grating varying along `axis` this averages along its lines.
std::vector<double> profileAlong(const GridImage& image, int axis);

/// Period (m) of the strongest periodic component of the image along `axis`: the profile across the lines (empty
/// entries as its mean), mean removed, under a Hann window; the peak of its discrete-time Fourier transform's
/// magnitude between 2 periods per field and the Nyquist frequency, found on a grid of 1/16 of a transform bin and
/// refined by a golden-section search of the continuous transform. Throws std::invalid_argument naming what is wrong
/// (axis, values, fewer than 4 filled entries, a profile without variation).
double gratingPitch(const GridImage& image, int axis);

/// Shift (m) of `image` against `reference` (one grid) along `axis`: a feature at coordinate u of the reference lies
/// at u + shift in the image. From the profiles along `axis` (empty entries as their mean), mean removed, under a Hann
/// window: their linear (zero-padded) cross-correlation with its spectrum weighted by cos^2(pi f) (f in cycles per
/// pixel: a sharp-edged specimen's harmonics alias near the Nyquist frequency with wrong phases; this keeps them
/// from pulling the peak). Of the correlation's local maxima at whole-pixel lags within `max_shift` (m; default a
/// quarter of the field) and within 80 % of the highest, the one nearest zero lag: a periodic specimen correlates
/// almost as well one period away, and a scan's displacement is the smallest one. Refined by a golden-section search
/// of the continuous correlation within a pixel of it; NaN when no peak lies within `max_shift`. Throws
/// std::invalid_argument naming what is wrong (axis, grids that differ, values, max_shift, fewer than 4 filled
/// entries, an image or a reference without variation along `axis`).
double registrationShift(const GridImage& image, const GridImage& reference, int axis, double max_shift = 0.0);

}  // namespace xystage_control
