#include "xystage_control/trajectory/trigger_events.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "refusal_text.h"

namespace xystage_control {

using refusal_text::fail;
using refusal_text::format;
using xystage_driver::trigger::kFrameStart;
using xystage_driver::trigger::kLineStart;
using xystage_driver::trigger::kPixelClock;

namespace {

/// PIXEL_CLOCK over one trace of `length` samples from `first`: pixel p starts at first + floor(p length / pixels).
void addPixelClock(std::size_t first, std::size_t length, std::size_t pixels, std::vector<std::uint8_t>* events) {
  for (std::size_t p = 0; p < pixels; ++p) {
    const std::size_t begin = first + p * length / pixels;
    const std::size_t end = first + (p + 1) * length / pixels;
    for (std::size_t k = begin; k < begin + (end - begin) / 2; ++k) (*events)[k] |= kPixelClock;
  }
}

}  // namespace

bool addTriggerEvents(const TrajectoryRequest& r, double sample_period, PreparedTrajectory* move,
                      std::string* why_not) {
  if (!std::isfinite(r.in_position_tolerance) || r.in_position_tolerance < 0.0) {
    return fail(why_not, format("in_position_tolerance must be a finite number >= 0 m (0 = default %g m)",
                                kDefaultInPositionTolerance) +
                             format(", got %g", r.in_position_tolerance));
  }
  move->in_position_tolerance = r.in_position_tolerance > 0.0 ? r.in_position_tolerance : kDefaultInPositionTolerance;
  if (!std::isfinite(r.in_position_dwell) || r.in_position_dwell < 0.0 || r.in_position_dwell > kMaxInPositionDwell) {
    return fail(why_not, format("in_position_dwell must be in [0, %g] s", kMaxInPositionDwell) +
                             format(" (0 = default %g s)", kDefaultInPositionDwell) +
                             format(", got %g", r.in_position_dwell));
  }
  const double dwell = r.in_position_dwell > 0.0 ? r.in_position_dwell : kDefaultInPositionDwell;
  move->in_position_dwell_samples =
      static_cast<std::uint32_t>(std::max<long long>(1, std::llround(dwell / sample_period)));
  if (r.raster_pixels < 0) {
    return fail(why_not, "raster_pixels must not be negative (got " + std::to_string(r.raster_pixels) + ")");
  }
  if (move->shape != Shape::kRaster) {
    if (r.raster_pixels != 0) {
      return fail(why_not, "raster_pixels is for RASTER goals only (got " + std::to_string(r.raster_pixels) + ")");
    }
    return true;
  }
  const std::size_t pixels = static_cast<std::size_t>(r.raster_pixels);
  std::size_t trace = move->trace_samples;  // the shortest trace (the grid rounds each to a whole sample)
  for (std::size_t j = 0; j < move->trace_starts.size(); ++j) {
    trace = std::min(trace, move->retrace_starts[j] - move->trace_starts[j]);
  }
  if (pixels > 0 && trace / pixels < kMinPixelSamples) {
    return fail(why_not, "raster_pixels " + std::to_string(pixels) + " gives pixels shorter than " +
                             std::to_string(kMinPixelSamples) + " samples on a " + std::to_string(trace) +
                             "-sample trace: at most " + std::to_string(trace / kMinPixelSamples) +
                             " pixels per line at this line rate (or a lower raster_line_rate)");
  }
  move->events.assign(move->properSamples(), 0);
  for (std::size_t j = 0; j < move->trace_starts.size(); ++j) {
    const std::size_t first = move->trace_starts[j];
    const std::size_t length = move->retrace_starts[j] - first;
    move->events[first] |= kLineStart | (j == 0 ? kFrameStart : 0u);
    if (pixels > 0) addPixelClock(first, length, pixels, &move->events);
  }
  return true;
}

}  // namespace xystage_control
