#include "xystage_control/supervision/scan_imaging.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace xystage_control {

namespace {
constexpr std::int64_t kMaxPixels = PixelGrid::kMaxPixels;
constexpr std::int64_t kMaxTotalPixels = 2048 * 2048;  // the images (trace and retrace) stay within about 100 MB
const char* const kAxis[2] = {"x", "y"};

template <class T>
std::string text(const T& value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

/// "" when the goal's other image fields are all zero.
std::string strayField(const ImageGoal& g) {
  if (g.pixels[0] != 0 || g.pixels[1] != 0) return "image_pixels";
  if (g.binning != 0) return "image_binning";
  if (g.origin[0] != 0.0 || g.origin[1] != 0.0) return "image_origin";
  if (g.size[0] != 0.0 || g.size[1] != 0.0) return "image_size";
  return "";
}

/// The extent the image covers when the goal gives none: a raster's rectangle, or the bounding box of a path's
/// reference over its imaged samples (a held axis: the point it holds, which has no extent).
bool defaultExtent(const TrajectoryRequest& request, const PreparedTrajectory& move, const ScanLines& lines,
                   AxisArray* origin, AxisArray* size, std::string* why) {
  if (move.shape == Shape::kRaster) {
    *origin = request.raster_origin;
    *size = request.raster_size;
    // A staircase's lines sit at o + j L / (lines - 1), both edges included: half a line spacing more on each side
    // puts every line in the middle of a row of pixels when the slow axis has one pixel per line (a ramp's lines
    // already tile the rectangle).
    const int slow = 1 - move.fast_axis;
    if (request.raster_slow_mode == 0 && request.raster_lines > 1) {
      const double spacing = request.raster_size[slow] / static_cast<double>(request.raster_lines - 1);
      (*origin)[slow] -= 0.5 * spacing;
      (*size)[slow] += spacing;
    }
    return true;
  }
  for (int a = 0; a < 2; ++a) {
    if (!move.moving[a]) {
      *why = std::string("image_size: the PATH does not move ") + (a == 0 ? "X" : "Y") +
             ", so it has no extent along " + kAxis[a] + " to image: give image_origin and image_size";
      return false;
    }
    const auto& r = move.reference[a];
    const auto first = r.begin() + static_cast<std::ptrdiff_t>(lines.first);
    const auto last = r.begin() + static_cast<std::ptrdiff_t>(lines.end);
    const auto [lo, hi] = std::minmax_element(first, last);
    if (*hi - *lo <= 0.0) {
      *why = std::string("image_size: the PATH has no extent along ") + kAxis[a] +
             " to image: give image_origin and image_size";
      return false;
    }
    // Widened by a millionth so that the path's maximum falls inside the last pixel (pixels are half-open).
    (*origin)[a] = *lo;
    (*size)[a] = (*hi - *lo) * (1.0 + 1e-6);
  }
  return true;
}
}  // namespace

std::optional<ImagePlan> planImage(const ImageGoal& goal, const TrajectoryRequest& request,
                                   const PreparedTrajectory& move, const std::vector<AuxInputLabel>& inputs,
                                   std::string* why) {
  why->clear();
  if (!goal.requested()) {
    const std::string stray = strayField(goal);
    if (!stray.empty()) *why = stray + " is set but image_input is empty: name the auxiliary input to image";
    return std::nullopt;
  }
  if (move.shape != Shape::kRaster && move.shape != Shape::kPath) {
    *why = std::string("image_input: only RASTER and PATH goals form an image, this goal is ") + shapeName(move.shape);
    return std::nullopt;
  }
  ImagePlan plan;
  const auto input = std::find_if(inputs.begin(), inputs.end(), [&](const AuxInputLabel& l) { return l.name == goal.input; });
  if (input == inputs.end()) {
    std::string names;
    for (const AuxInputLabel& l : inputs) names += (names.empty() ? "" : ", ") + l.name;
    *why = "image_input '" + goal.input + "' is not one of the driver's auxiliary inputs (" +
           (names.empty() ? "it has none" : names) + "; the driver's ~aux_inputs names them)";
    return std::nullopt;
  }
  if (input - inputs.begin() >= xystage_driver::kAuxInputCount) {
    *why = "image_input '" + goal.input + "' is beyond the " + std::to_string(xystage_driver::kAuxInputCount) +
           " auxiliary inputs a sample carries";
    return std::nullopt;
  }
  plan.input = *input;
  plan.request.aux_input = static_cast<int>(input - inputs.begin());
  if (goal.binning != 0 && goal.binning != 1) {
    *why = "image_binning must be IMAGE_BINNING_MEASURED (0) or IMAGE_BINNING_REFERENCE (1), got " +
           std::to_string(goal.binning);
    return std::nullopt;
  }
  plan.request.binning = goal.binning == 0 ? Binning::kMeasured : Binning::kReference;
  for (int a = 0; a < 2; ++a) {
    if (goal.pixels[a] < 1 || goal.pixels[a] > kMaxPixels) {
      *why = "image_pixels[" + std::to_string(a) + "] (along " + kAxis[a] + ") must be 1 .. " +
             std::to_string(kMaxPixels) + ", got " + std::to_string(goal.pixels[a]);
      return std::nullopt;
    }
    if (!std::isfinite(goal.origin[a])) {
      *why = "image_origin[" + std::to_string(a) + "] must be finite (m), got " + text(goal.origin[a]);
      return std::nullopt;
    }
    if (!(std::isfinite(goal.size[a]) && goal.size[a] >= 0.0)) {
      *why = "image_size[" + std::to_string(a) + "] must be >= 0 m (both 0: the scan's own extent), got " +
             text(goal.size[a]);
      return std::nullopt;
    }
  }
  // The samples imaged, counted from the start of the trajectory proper: a raster from its first trace to the end
  // of its last retrace, a path over its metrics window (without the preview and post-view rests).
  const std::size_t proper = move.properSamples();
  plan.lines.end = proper - std::min(proper, move.trailing_samples);
  if (move.shape == Shape::kRaster) {
    plan.lines.first = move.trace_starts.empty() ? 0 : move.trace_starts.front();
    plan.lines.line_first.assign(move.trace_starts.begin(), move.trace_starts.end());
    plan.lines.retrace_first.assign(move.retrace_starts.begin(), move.retrace_starts.end());
    plan.request.fast_axis = move.fast_axis;
    const int f = move.fast_axis;
    if (goal.pixels[f] > static_cast<std::int64_t>(move.trace_samples)) {
      *why = "image_pixels[" + std::to_string(f) + "] (along " + kAxis[f] + ", the fast axis) must be at most the " +
             std::to_string(move.trace_samples) + " samples of a trace, got " + std::to_string(goal.pixels[f]) +
             ": a pixel with no sample of its own";
      return std::nullopt;
    }
  } else {
    plan.lines.first = std::min(move.settling_samples, plan.lines.end);
    plan.request.fast_axis = 0;
    const std::uint64_t samples = plan.lines.end - plan.lines.first;
    const std::uint64_t pixels = static_cast<std::uint64_t>(goal.pixels[0] * goal.pixels[1]);
    if (pixels > samples) {
      *why = "image_pixels: " + std::to_string(goal.pixels[0]) + " x " + std::to_string(goal.pixels[1]) +
             " pixels is more than the PATH's " + std::to_string(samples) + " samples";
      return std::nullopt;
    }
  }
  if (plan.lines.end <= plan.lines.first) {
    *why = "image_input: the scan has no sample to image";
    return std::nullopt;
  }
  const bool own_extent = goal.size[0] == 0.0 && goal.size[1] == 0.0;
  if (own_extent) {
    if (goal.origin[0] != 0.0 || goal.origin[1] != 0.0) {
      *why = "image_origin is set but image_size is 0: give both, or neither (the scan's own extent)";
      return std::nullopt;
    }
    if (!defaultExtent(request, move, plan.lines, &plan.request.grid.origin, &plan.request.grid.size, why)) {
      return std::nullopt;
    }
  } else {
    for (int a = 0; a < 2; ++a) {
      if (goal.size[a] <= 0.0) {
        *why = "image_size[" + std::to_string(a) + "] must be > 0 m when the other is given, got " + text(goal.size[a]);
        return std::nullopt;
      }
    }
    plan.request.grid.origin = goal.origin;
    plan.request.grid.size = goal.size;
  }
  plan.request.grid.pixels = {static_cast<int>(goal.pixels[0]), static_cast<int>(goal.pixels[1])};
  if (goal.pixels[0] * goal.pixels[1] > kMaxTotalPixels) {
    *why = "image_pixels: " + std::to_string(goal.pixels[0]) + " x " + std::to_string(goal.pixels[1]) +
           " pixels is more than the " + std::to_string(kMaxTotalPixels) + " an image may have (2048 x 2048)";
    return std::nullopt;
  }
  try {
    plan.request.validate();
  } catch (const std::invalid_argument& e) {
    *why = e.what();
    return std::nullopt;
  }
  return plan;
}

}  // namespace xystage_control
