#include "scan_image_publisher.h"

#include <xmlrpcpp/XmlRpcValue.h>

namespace xystage_control {

ScanImagePublisher::ScanImagePublisher(ros::NodeHandle& private_nh)
    : trace_(private_nh.advertise<xystage_msgs::ScanImage>("image/trace", 2)),
      retrace_(private_nh.advertise<xystage_msgs::ScanImage>("image/retrace", 2)),
      trace_mean_(private_nh.advertise<sensor_msgs::Image>("image/trace/mean", 2)) {}

void ScanImagePublisher::publishChanged(ScanImager& imager, const ScanImageLabels& labels, bool complete) {
  const double now = ros::Time::now().toSec();
  const bool has_retrace = !imager.lines().line_first.empty();
  int first = 0, last = 0;
  if (imager.trace().takeChangedRows(&first, &last) || complete) {
    const auto m = toScanImageMessage(imager.trace(), xystage_msgs::ScanImage::TRACE, imager.request().binning, labels,
                                      now, complete);
    trace_.publish(m);
    trace_mean_.publish(toImageMessage(imager.trace(), labels.frame_id, now, RowOrder::kHighestYFirst));
  }
  if (has_retrace && (imager.retrace().takeChangedRows(&first, &last) || complete)) {
    retrace_.publish(toScanImageMessage(imager.retrace(), xystage_msgs::ScanImage::RETRACE, imager.request().binning,
                                        labels, now, complete));
  }
}

std::vector<AuxInputLabel> driverAuxInputs(const std::string& driver_ns) {
  std::vector<AuxInputLabel> inputs;
  XmlRpc::XmlRpcValue list;
  if (!ros::param::get(driver_ns + "/aux_inputs", list) || list.getType() != XmlRpc::XmlRpcValue::TypeArray) {
    return inputs;
  }
  for (int i = 0; i < list.size(); ++i) {
    XmlRpc::XmlRpcValue& entry = list[i];
    AuxInputLabel label{"", "V"};  // the driver's default unit
    if (entry.getType() == XmlRpc::XmlRpcValue::TypeStruct) {
      if (entry.hasMember("name") && entry["name"].getType() == XmlRpc::XmlRpcValue::TypeString) {
        label.name = static_cast<std::string>(entry["name"]);
      }
      if (entry.hasMember("unit") && entry["unit"].getType() == XmlRpc::XmlRpcValue::TypeString) {
        label.unit = static_cast<std::string>(entry["unit"]);
      }
    }
    inputs.push_back(label);  // a malformed entry keeps its place (the driver refused to start with it anyway)
  }
  return inputs;
}

}  // namespace xystage_control
