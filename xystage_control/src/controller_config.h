// The controller nodelet's parameters: read from the parameter server into the core's types, validated, with
// every error naming the full parameter. Also the dynamic_reconfigure side of the gain table (gain_table.h).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <ros/node_handle.h>

#include "xystage_control/GainsConfig.h"
#include "xystage_control/goal_supervisor.h"
#include "xystage_control/trajectory.h"
#include "xystage_control/trajectory_control_law.h"

namespace xystage_control {

struct ControllerConfig {
  double sample_period = 5e-5;  ///< s, nominal_plant/sample_period
  std::string loop_name;        ///< ~loop: the driver's registry name
  double loop_timeout = 10.0;   ///< s before a missing loop is reported
  SupervisorSettings supervisor;
  PidParameterSet gains;
  std::unique_ptr<TrajectoryBuilder> builder;
  std::vector<std::string> notes;  ///< what to log: the gains in use and where they came from, margins
};

/// Reads nominal_plant/*, stage/* (in `nh`) and controller.yaml's parameters (in `pnh`). Throws
/// std::runtime_error naming the full parameter on a missing, malformed or out-of-range value.
ControllerConfig loadControllerConfig(const ros::NodeHandle& nh, const ros::NodeHandle& pnh);

/// Seed `pnh`'s dynamic_reconfigure parameters (x_kp, ...) with the gains in use, before its server starts.
void seedReconfigure(const ros::NodeHandle& pnh, const PidParameterSet& gains);

/// Axis `axis` (0 = x, 1 = y) of a GainsConfig as PidGains, on top of `base` (limits and anything not in the
/// table kept). Throws std::invalid_argument when the config lacks a name of the table.
PidGains gainsFromReconfigure(const GainsConfig& config, int axis, PidGains base);

}  // namespace xystage_control
