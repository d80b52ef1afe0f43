// The controller nodelet's parameters, read through the shared loader (xystage_params: every refusal names
// the full key and the file it came from, defaults are logged with their value): nominal_plant/ and stage/
// by the driver's own readers (xystage_driver_params), controller.yaml here. The rules live in the settings
// structs' validate() (ControllerSettings and the core structs it nests), never in the loader. Also the
// dynamic_reconfigure side of the gain table (gain_table.h).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <ros/node_handle.h>

#include "xystage_control/GainsConfig.h"
#include "xystage_control/supervision/goal_supervisor.h"
#include "xystage_control/control/gain_design.h"
#include "xystage_control/control/loop_design.h"
#include "xystage_control/learning/learning.h"
#include "xystage_control/learning/learning_goal.h"
#include "xystage_control/trajectory/trajectory.h"
#include "xystage_control/trajectory/trajectory_builder.h"
#include "xystage_control/law/trajectory_control_law.h"
#include "xystage_driver/linear_plant.h"
#include "xystage_params/param_tree.h"

namespace xystage_control {

/// Everything the controller reads, ROS-free. Field paths (what validate() names): "sample_period",
/// "trajectory.max_frequency", "supervisor.feedback_period", "gain_design.phase_margin", "x.kp",
/// "y.notch1.frequency", "loop_timeout", "loop_name".
struct ControllerSettings {
  double sample_period = 5e-5;  ///< s, nominal_plant/sample_period
  TrajectorySettings trajectory;
  SupervisorSettings supervisor;
  GainDesign gain_design;
  std::array<PidGains, 2> axes{};      ///< x, y
  double loop_timeout = 10.0;          ///< s before a missing loop is reported
  std::string loop_name;               ///< the driver's registry name
  bool allow_unstable_gains = false;   ///< accept gains below MarginRequirement on the nominal plant (warned)
  learning::LearningOptions learning;  ///< "learning.learning_gain", ...
  std::string learning_directory;      ///< "learning.directory": where learned corrections are saved

  /// Throws xystage_params::ConfigError naming the fields.
  void validate() const;
};

/// home/: where the controller takes the stage once it has attached (instead of leaving it on its 0 V rails).
struct HomeSettings {
  std::array<double, 2> position{18.0e-6, 18.0e-6};  ///< m, strictly inside DC gain x (voltage_min .. voltage_max)
  bool at_start = true;                               ///< approach it smoothly after attaching (launch arg home)
};

struct ControllerConfig {
  double sample_period = 5e-5;        ///< s, nominal_plant/sample_period
  HomeSettings home;                  ///< home/position, home/at_start
  std::string loop_name;              ///< ~loop: the driver's registry name
  double loop_timeout = 10.0;         ///< s before a missing loop is reported
  bool allow_unstable_gains = false;  ///< ~allow_unstable_gains: gain sets short of the margins are warned, not refused
  SupervisorSettings supervisor;
  PidParameterSet gains;
  std::unique_ptr<TrajectoryBuilder> builder;
  std::vector<xystage_driver::TransferFunction> plants;  ///< x, y: the nominal plants the feedforward inverts (m/V)
  learning::LearningOptions learning;                    ///< learning/: the defaults of a learning goal
  std::string learning_directory;  ///< learning/directory, resolved ("" in the file: $ROS_HOME/xystage/learned)
  std::vector<std::string> notes;  ///< what to log: the gains in use and where they came from, margins
};

/// The STEP of both axes to `home` in FEEDBACK, with the builder's default approach and hold.
TrajectoryRequest homeRequest(const HomeSettings& home);

/// Reads nominal_plant/*, stage/* and the controller's namespace `controller` ("controller", relative to the
/// tree's root /xystage). Throws xystage_params::ParamError naming the full key and its file.
ControllerConfig loadControllerConfig(const xystage_params::ParamTree& tree, const std::string& controller);
/// The same from the master: the tree under nh's namespace; `name` is the nodelet's full name.
ControllerConfig loadControllerConfig(const ros::NodeHandle& nh, const std::string& name);

/// What every learning goal gets from the controller's config: sample period, plants, the gains in use, learning/
/// and its directory, the amplifier range (the narrower of the two axes').
LearningSetup learningSetup(const ControllerConfig& config);

/// learning/directory when the file leaves it empty: $ROS_HOME/xystage/learned, or ~/.ros/xystage/learned.
std::string defaultLearningDirectory();

/// Seed `pnh`'s dynamic_reconfigure parameters (x_kp, ...) with the gains in use, before its server starts.
void seedReconfigure(const ros::NodeHandle& pnh, const PidParameterSet& gains);

/// A gain set from dynamic_reconfigure, checked as the start-up set is: each axis's values finite and in their
/// gain-table range (checkGainValues, named as `prefix` + the parameter), then acceptGains on the nominal plant with
/// config.allow_unstable_gains. "" when accepted, with *next and *margins filled and each allowed shortfall worded in
/// *warnings; otherwise what refused it (the first axis that failed).
std::string acceptReconfigure(const GainsConfig& c, const ControllerConfig& config, const std::string& prefix,
                              PidParameterSet* next, std::array<LoopMargins, 2>* margins,
                              std::vector<std::string>* warnings);

/// Axis `axis` (0 = x, 1 = y) of a GainsConfig as PidGains, on top of `base` (limits and anything not in the
/// table kept). Throws std::invalid_argument when the config lacks a name of the table.
PidGains gainsFromReconfigure(const GainsConfig& config, int axis, PidGains base);

}  // namespace xystage_control
