#include "driver_commands.h"

#include <cmath>

#include <ros/console.h>

namespace xystage_driver {

DriverCommands::DriverCommands(ros::NodeHandle& nh, ros::NodeHandle& pnh, const DriverConfig& config,
                               SampleLoop& loop, Device& device, const ControllerLossHandler& controller,
                               const MasterLossHandler& master, const std::string& who)
    : loop_(loop),
      device_(device),
      controller_(controller),
      master_(master),
      loop_config_(config.loop),
      backend_(config.backend),
      who_(who),
      open_loop_key_(pnh.resolveName("open_loop/enabled")),
      open_loop_(config.exposure.open_loop_enabled),
      fault_injection_(config.exposure.fault_injection_enabled) {
  // Subscribed either way: refused commands are counted and warned about, not silently dropped.
  command_sub_ = nh.subscribe("voltage_command", 10, &DriverCommands::onVoltageCommand, this);
  reset_srv_ = pnh.advertiseService("reset_fault", &DriverCommands::onResetFault, this);
  advance_sub_ = pnh.subscribe("advance", 10, &DriverCommands::onAdvance, this);
  if (fault_injection_) inject_srv_ = pnh.advertiseService("inject_fault", &DriverCommands::onInjectFault, this);
  ROS_INFO_NAMED(who_, "%s: open-loop voltage_command %s; inject_fault %s", who_.c_str(),
                 open_loop_ ? "ENABLED (~open_loop/enabled)" : "refused", fault_injection_ ? "advertised" : "off");
}

void DriverCommands::onVoltageCommand(const xystage_msgs::VoltageCommand::ConstPtr& msg) {
  if (!open_loop_) {
    refused_.fetch_add(1, std::memory_order_relaxed);
    ROS_WARN_THROTTLE_NAMED(1.0, who_,
                            "%s: voltage_command refused: open-loop commands are off (set %s true, launch arg "
                            "open_loop:=true); %llu refused so far",
                            who_.c_str(), open_loop_key_.c_str(),
                            static_cast<unsigned long long>(refused_.load(std::memory_order_relaxed)));
    return;
  }
  if (controller_.lost()) {
    refused_.fetch_add(1, std::memory_order_relaxed);
    ROS_WARN_THROTTLE_NAMED(1.0, who_, "%s: voltage_command refused: the controller went away; the output stays held",
                            who_.c_str());
    return;
  }
  const AxisArray v{msg->voltage[0], msg->voltage[1]};
  std::string why;
  if (!loop_.setVoltageCommand(v, &why)) {
    ROS_WARN_THROTTLE_NAMED(1.0, who_, "%s: voltage_command ignored: %s", who_.c_str(), why.c_str());
    return;
  }
  const SafetyConfig& limits = loop_config_.safety;
  for (int a = 0; a < kAxisCount; ++a) {
    if (v[a] < limits.voltage_min[a] || v[a] > limits.voltage_max[a]) {
      ROS_WARN_THROTTLE_NAMED(1.0, who_, "%s: voltage_command %.3f V on %s is outside [%.1f, %.1f] V: clamped",
                              who_.c_str(), v[a], a == kAxisX ? "X" : "Y", limits.voltage_min[a],
                              limits.voltage_max[a]);
    }
  }
  if (loop_.statistics().fault_flags & fault::kSafeState) {
    ROS_WARN_THROTTLE_NAMED(1.0, who_, "%s: voltage_command stored, but the loop holds its safe state until reset_fault",
                            who_.c_str());
  }
}

void DriverCommands::onAdvance(const std_msgs::Float64::ConstPtr& msg) {
  const double seconds = msg->data;
  if (!std::isfinite(seconds) || seconds <= 0.0 || seconds > 3600.0) {
    ROS_WARN_NAMED(who_, "%s: advance refused: %g s is not in (0, 3600] s of loop time", who_.c_str(), seconds);
    return;
  }
  loop_.requestSamples(static_cast<std::uint64_t>(std::ceil(seconds / loop_config_.sample_period)));
}

bool DriverCommands::onResetFault(xystage_msgs::ResetFault::Request&, xystage_msgs::ResetFault::Response& res) {
  const std::string refusal = master_.resetRefusal();
  if (!refusal.empty()) {
    res.success = false;
    res.message = refusal;
    ROS_INFO_NAMED(who_, "%s: reset_fault: %s", who_.c_str(), res.message.c_str());
    return true;
  }
  std::string why;
  std::uint32_t cleared = 0;
  res.success = loop_.resetFault(&why, &cleared);
  // The device's account of the errors it had while the fault was present ends with it: a later DEVICE_ERROR
  // names its own call and channel, not one that failed before this reset.
  if (res.success) device_.takeIoErrorDetail();
  res.cleared_flags = cleared;
  res.message = res.success ? "cleared " + describeFaultFlags(cleared) : why;
  ROS_INFO_NAMED(who_, "%s: reset_fault: %s", who_.c_str(), res.message.c_str());
  return true;
}

std::string DriverCommands::refuseInjection(const xystage_msgs::InjectFault::Request& req) const {
  if (backend_ != "simulator") return "fault injection is refused on the '" + backend_ + "' hardware backend";
  if (req.fault > xystage_msgs::InjectFault::Request::ESTOP) return "unknown fault " + std::to_string(req.fault);
  if (req.axis > 1) return "axis must be 0 (X) or 1 (Y), got " + std::to_string(req.axis);
  if (!std::isfinite(req.duration) || req.duration < 0.0 || !std::isfinite(req.value)) {
    return "duration must be >= 0 s and value finite";
  }
  return "";
}

bool DriverCommands::onInjectFault(xystage_msgs::InjectFault::Request& req, xystage_msgs::InjectFault::Response& res) {
  res.success = false;
  res.message = refuseInjection(req);
  if (!res.message.empty()) return true;
  FaultInjection f;
  f.kind = static_cast<FaultKind>(req.fault);
  f.axis = req.axis;
  f.value = req.value;
  f.duration_samples = static_cast<std::uint64_t>(std::llround(req.duration / loop_config_.sample_period));
  if (req.duration > 0.0 && f.duration_samples == 0) f.duration_samples = 1;
  std::string why;
  res.success = device_.injectFault(f, &why);  // the simulator is wrapped in a FaultInjectingDevice
  // A paused lockstep loop runs the fault's samples and long enough to detect a stuck sensor.
  if (res.success) loop_.requestSamples(f.duration_samples + loop_config_.safety.stuck_samples + 1);
  res.message = res.success ? "injected" : why;
  ROS_INFO_NAMED(who_, "%s: inject_fault %d on axis %d: %s", who_.c_str(), req.fault, req.axis, res.message.c_str());
  return true;
}

}  // namespace xystage_driver
