#include "xystage_params/ros/ros_param_tree.h"

#include <ros/console.h>

namespace xystage_params {

ParamTree fetchParamTree(const ros::NodeHandle& nh, const std::string& who) {
  XmlRpc::XmlRpcValue root;
  if (!nh.getParam(nh.getNamespace(), root) || root.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    root = XmlRpc::XmlRpcValue();
    root.begin();  // makes it an empty struct
  }
  return ParamTree(root, nh.getNamespace(),
                   [who](const std::string& line) { ROS_INFO("%s: %s", who.c_str(), line.c_str()); });
}

std::string relativeName(const ros::NodeHandle& nh, const std::string& full_name) {
  std::string ns = nh.getNamespace();
  if (ns.empty() || ns.back() != '/') ns += "/";
  return full_name.compare(0, ns.size(), ns) == 0 ? full_name.substr(ns.size()) : full_name;
}

}  // namespace xystage_params
