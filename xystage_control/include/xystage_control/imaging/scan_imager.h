// The images of one scan goal: each full-rate sample of the goal goes, by its measured position (the default: the
// image is where the stage was) or by its reference (where it was told to be), into the trace or the retrace image
// of one auxiliary input. A RASTER's samples are told apart by its line and retrace start indices; a PATH has one
// image (the trace). Non-real-time: fed from the samples' drain, in index order.
#pragma once

#include <cstdint>
#include <vector>

#include "xystage_control/imaging/scan_image.h"
#include "xystage_driver/sample.h"

namespace xystage_control {

enum class Binning : std::uint8_t { kMeasured = 0, kReference = 1 };

struct ImageRequest {
  PixelGrid grid;
  int aux_input = 0;  ///< index into the samples' aux values (driver ~aux_inputs order)
  Binning binning = Binning::kMeasured;
  int fast_axis = 0;  ///< 0 = x, 1 = y (a RASTER's fast axis; for the trace-retrace shift)
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The loop indices that bound a scan's parts: traces from line_first[k] to retrace_first[k], retraces from
/// retrace_first[k] to line_first[k + 1] (the last to `end`). Empty lists: everything in [first, end) is trace.
struct ScanLines {
  std::uint64_t first = 0, end = 0;
  std::vector<std::uint64_t> line_first, retrace_first;
};

/// What a result says about the images.
struct ImageFigures {
  double trace_filled = 0.0, retrace_filled = 0.0;  ///< fraction of pixels with a sample
  double value_min = 0.0, value_max = 0.0;          ///< of the trace image's pixels (the input's unit)
  double trace_retrace_shift = 0.0;                 ///< m, along the fast axis (NaN without a retrace image)
  std::uint64_t samples_used = 0;                   ///< samples in a pixel of either image
};

class ScanImager {
 public:
  ScanImager(const ImageRequest& request, const ScanLines& lines);  ///< validates both

  /// Samples in index order, placed by their loop index (`lines` in loop indices).
  void addSamples(const xystage_driver::Sample* samples, std::size_t count);
  /// One sample at `index` on the scale of `lines` (e.g. the sample of the trajectory proper), indices ascending.
  void add(std::uint64_t index, const xystage_driver::Sample& sample);
  /// Every sample of the scan has been seen (index >= end).
  bool complete() const noexcept { return next_index_ >= lines_.end; }

  const ScanImage& trace() const noexcept { return trace_; }
  const ScanImage& retrace() const noexcept { return retrace_; }
  ScanImage& trace() noexcept { return trace_; }
  ScanImage& retrace() noexcept { return retrace_; }
  const ImageRequest& request() const noexcept { return request_; }
  const ScanLines& lines() const noexcept { return lines_; }
  ImageFigures figures() const;

 private:
  bool inRetrace(std::uint64_t index) noexcept;

  ImageRequest request_;
  ScanLines lines_;
  ScanImage trace_, retrace_;
  std::size_t line_ = 0;  // the line whose part the last sample was in (indices come in order)
  std::uint64_t next_index_ = 0, used_ = 0;
};

}  // namespace xystage_control
