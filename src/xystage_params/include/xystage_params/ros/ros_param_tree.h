// Fetching a ParamTree from the ROS master (the only part of the loader that talks to it).
#pragma once

#include <string>

#include <ros/node_handle.h>

#include "xystage_params/param_tree.h"

namespace xystage_params {

/// Every parameter under nh's namespace in one call; defaults used are logged with ROS_INFO, prefixed
/// with `who` ("/xystage/driver: ..."). An empty namespace on the master gives an empty tree (every
/// required key then reports itself missing).
ParamTree fetchParamTree(const ros::NodeHandle& nh, const std::string& who);

/// `full_name` ("/xystage/driver") relative to nh's namespace ("/xystage"): "driver".
std::string relativeName(const ros::NodeHandle& nh, const std::string& full_name);

}  // namespace xystage_params
