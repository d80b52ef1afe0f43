#include "scan_image_messages.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include <sensor_msgs/image_encodings.h>

namespace xystage_control {

namespace {
template <class T>
void fill(sensor_msgs::Image* out, const ScanImage& image, const std::string& encoding, const std::vector<T>& values,
          const std::string& frame_id, double stamp_time) {
  out->header.frame_id = frame_id;
  out->header.stamp.fromSec(stamp_time);
  out->width = static_cast<std::uint32_t>(image.grid().pixels[0]);
  out->height = static_cast<std::uint32_t>(image.grid().pixels[1]);
  out->encoding = encoding;
  out->is_bigendian = 0;
  out->step = out->width * sizeof(T);
  out->data.resize(static_cast<std::size_t>(out->step) * out->height);
  std::memcpy(out->data.data(), values.data(), out->data.size());
}
}  // namespace

sensor_msgs::Image toImageMessage(const ScanImage& image, const std::string& frame_id, double stamp_time,
                                  RowOrder order) {
  std::vector<float> rows = image.rows();
  if (order == RowOrder::kHighestYFirst) {
    const std::size_t width = static_cast<std::size_t>(image.grid().pixels[0]);
    const std::size_t height = static_cast<std::size_t>(image.grid().pixels[1]);
    for (std::size_t top = 0, bottom = height - 1; top < bottom; ++top, --bottom) {
      std::swap_ranges(rows.begin() + top * width, rows.begin() + (top + 1) * width, rows.begin() + bottom * width);
    }
  }
  sensor_msgs::Image out;
  fill(&out, image, sensor_msgs::image_encodings::TYPE_32FC1, rows, frame_id, stamp_time);
  return out;
}

xystage_msgs::ScanImage toScanImageMessage(const ScanImage& image, std::uint8_t part, Binning binning,
                                           const ScanImageLabels& labels, double stamp_time, bool complete) {
  xystage_msgs::ScanImage m;
  m.header.frame_id = labels.frame_id;
  m.header.stamp.fromSec(stamp_time);
  m.goal_id = labels.goal_id;
  m.part = part;
  m.binning = binning == Binning::kMeasured ? xystage_msgs::ScanImage::BINNING_MEASURED
                                            : xystage_msgs::ScanImage::BINNING_REFERENCE;
  m.input_name = labels.input_name;
  m.input_unit = labels.input_unit;
  const auto pixel = image.grid().pixelSize();
  m.origin = {image.grid().origin[0], image.grid().origin[1]};
  m.pixel_size = {pixel[0], pixel[1]};
  m.complete = complete;
  m.image = toImageMessage(image, labels.frame_id, stamp_time);
  const std::vector<std::uint32_t>& counts = image.counts();
  std::vector<std::int32_t> signed_counts(counts.begin(), counts.end());
  fill(&m.counts, image, sensor_msgs::image_encodings::TYPE_32SC1, signed_counts, labels.frame_id, stamp_time);
  return m;
}

void fillImageResult(const ScanImager& imager, const ScanImageLabels& labels, double stamp_time, bool complete,
                     xystage_msgs::TrajectoryResult* r) {
  const Binning binning = imager.request().binning;
  const bool has_retrace = !imager.lines().line_first.empty();
  r->images.clear();
  r->images.push_back(
      toScanImageMessage(imager.trace(), xystage_msgs::ScanImage::TRACE, binning, labels, stamp_time, complete));
  if (has_retrace) {
    r->images.push_back(
        toScanImageMessage(imager.retrace(), xystage_msgs::ScanImage::RETRACE, binning, labels, stamp_time, complete));
  }
  const ImageFigures f = imager.figures();
  r->image_trace_filled = f.trace_filled;
  r->image_retrace_filled = has_retrace ? f.retrace_filled : std::nan("");
  r->image_range = {f.value_min, f.value_max};
  r->image_trace_retrace_shift = has_retrace ? f.trace_retrace_shift : std::nan("");
  r->image_samples = f.samples_used;
}

}  // namespace xystage_control
