// The old path of ros/ros_param_tree.h, kept for the includes of packages not yet moved to it (the layer
// table in docs/architecture.md counts this file in the ros layer).
#pragma once

#include "xystage_params/ros/ros_param_tree.h"
