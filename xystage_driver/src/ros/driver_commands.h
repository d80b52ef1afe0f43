// What the driver takes from outside besides a control law (docs/security.md): voltage_command, followed only
// with ~open_loop/enabled and while no controller was lost; ~reset_fault; ~inject_fault, advertised only with
// ~fault_injection/enabled and refused on hardware backends. Refused commands are counted and warned about.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include <ros/node_handle.h>
#include <ros/service_server.h>
#include <ros/subscriber.h>
#include <std_msgs/Float64.h>

#include <xystage_msgs/InjectFault.h>
#include <xystage_msgs/ResetFault.h>
#include <xystage_msgs/VoltageCommand.h>

#include "controller_loss_handler.h"
#include "master_loss_handler.h"
#include "xystage_driver/device.h"
#include "xystage_driver/driver_config.h"
#include "xystage_driver/sample_loop.h"

namespace xystage_driver {

class DriverCommands {
 public:
  /// Subscribes voltage_command in nh's namespace, advertises reset_fault (and inject_fault) in pnh's. The
  /// loop, device and handlers must outlive this object.
  DriverCommands(ros::NodeHandle& nh, ros::NodeHandle& pnh, const DriverConfig& config, SampleLoop& loop,
                 Device& device, const ControllerLossHandler& controller, const MasterLossHandler& master,
                 const std::string& who);

  bool openLoopEnabled() const { return open_loop_; }
  bool faultInjectionEnabled() const { return fault_injection_; }
  std::uint64_t refusedCommands() const { return refused_.load(std::memory_order_relaxed); }

 private:
  void onVoltageCommand(const xystage_msgs::VoltageCommand::ConstPtr& msg);
  void onAdvance(const std_msgs::Float64::ConstPtr& msg);
  bool onResetFault(xystage_msgs::ResetFault::Request&, xystage_msgs::ResetFault::Response& res);
  bool onInjectFault(xystage_msgs::InjectFault::Request& req, xystage_msgs::InjectFault::Response& res);
  /// Why a fault injection request is refused ("" when it is not).
  std::string refuseInjection(const xystage_msgs::InjectFault::Request& req) const;

  SampleLoop& loop_;
  Device& device_;
  const ControllerLossHandler& controller_;
  const MasterLossHandler& master_;
  LoopConfig loop_config_;
  std::string backend_;
  std::string who_;
  std::string open_loop_key_;  ///< the resolved ~open_loop/enabled, for the refusal message
  bool open_loop_ = false;
  bool fault_injection_ = false;
  std::atomic<std::uint64_t> refused_{0};
  ros::Subscriber command_sub_, advance_sub_;
  ros::ServiceServer reset_srv_, inject_srv_;
};

}  // namespace xystage_driver
