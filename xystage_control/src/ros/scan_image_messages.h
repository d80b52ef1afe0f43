// A scan's image as a message: xystage_msgs/ScanImage (the means as a 32FC1 sensor_msgs/Image with NaN where empty,
// the counts as 32SC1, the grid's origin and pixel size) for clients and the bag, and the bare 32FC1 image for rviz.
#pragma once

#include <string>

#include <sensor_msgs/Image.h>
#include <xystage_msgs/ScanImage.h>
#include <xystage_msgs/TrajectoryResult.h>

#include "xystage_control/imaging/scan_imager.h"

namespace xystage_control {

struct ScanImageLabels {
  std::string goal_id, input_name, input_unit, frame_id;
};

/// `part`: xystage_msgs::ScanImage::TRACE or RETRACE; `stamp_time` s of loop time of the latest sample.
xystage_msgs::ScanImage toScanImageMessage(const ScanImage& image, std::uint8_t part, Binning binning,
                                           const ScanImageLabels& labels, double stamp_time, bool complete);

/// The order of an image's rows: ScanImage's (row 0 = the lowest y, as in a Gwyddion field and the counts), or an
/// image viewer's (row 0 at the top = the highest y: the scan as seen from above the stage, x right, y up).
enum class RowOrder { kLowestYFirst, kHighestYFirst };

/// The means as a 32FC1 image, NaN where empty.
sensor_msgs::Image toImageMessage(const ScanImage& image, const std::string& frame_id, double stamp_time,
                                  RowOrder order = RowOrder::kLowestYFirst);

/// The result's image part: the trace image (and a RASTER's retrace) with `complete`, and the figures.
void fillImageResult(const ScanImager& imager, const ScanImageLabels& labels, double stamp_time, bool complete,
                     xystage_msgs::TrajectoryResult* result);

}  // namespace xystage_control
