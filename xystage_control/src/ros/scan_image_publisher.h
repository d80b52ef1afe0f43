// The images of a scan goal on topics while they build: ~image/trace and ~image/retrace (xystage_msgs/ScanImage,
// for clients, the live view and the bag) and ~image/trace/mean (the bare 32FC1 sensor_msgs/Image for rviz's Image
// display and image viewers, its top row the highest y: the scan as seen from above the stage). An image is published when rows were added to it since the last time, and once more when complete.
#pragma once

#include <string>
#include <vector>

#include <ros/ros.h>

#include "scan_image_messages.h"
#include "xystage_control/supervision/scan_imaging.h"

namespace xystage_control {

class ScanImagePublisher {
 public:
  explicit ScanImagePublisher(ros::NodeHandle& private_nh);

  /// The images of `imager` whose rows changed (all of them when `complete`), stamped now.
  void publishChanged(ScanImager& imager, const ScanImageLabels& labels, bool complete);

 private:
  ros::Publisher trace_, retrace_, trace_mean_;
};

/// The driver's auxiliary inputs (its ~aux_inputs: name and unit of each, in the samples' order) read from the
/// parameter server under `driver_ns`; empty when it lists none.
std::vector<AuxInputLabel> driverAuxInputs(const std::string& driver_ns);

}  // namespace xystage_control
