// xystage_driver/DriverNodelet: owns the Device and the SampleLoop, registers the loop in the
// LoopRegistry under the nodelet's resolved name, and wires the ROS interface out of small parts:
// RosSamplePublisher (topics, /clock on DriverClock's terms), DriverCommands (voltage_command, reset_fault,
// inject_fault), ControllerLossHandler and MasterLossHandler (what happens when either goes away),
// RecorderFollower (lockstep behind a recorder) and DriverDiagnostics.
// Parameters: config/driver.yaml (private), config/simulator.yaml (~simulator), config/plant.yaml
// (nominal_plant) and config/stage.yaml (stage) in the parent namespace (ros/ros_params.h).
// Refused parameters make onInit() throw, which unloads the nodelet (nodelet's Loader::load catches it).
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include "controller_loss_handler.h"
#include "driver_clock.h"
#include "driver_commands.h"
#include "driver_diagnostics.h"
#include "master_loss_handler.h"
#include "recorder_follower.h"
#include "xystage_driver/device_factory.h"
#include "xystage_driver/loop_host.h"
#include "xystage_driver/ros/ros_params.h"
#include "xystage_driver/ros/ros_sample_publisher.h"
#include "xystage_driver/sample_loop.h"
#include "xystage_params/ros/ros_param_tree.h"

namespace xystage_driver {

class DriverNodelet : public nodelet::Nodelet {
 public:
  ~DriverNodelet() override { shutdown(); }

 private:
  void onInit() override {
    try {
      configure();
    } catch (const ParamError& e) {
      // A refused configuration unloads the nodelet: the manager's load service fails, `nodelet load`
      // exits non-zero and required="true" stops the stack with this message.
      NODELET_FATAL("%s: refusing to start: %s", getName().c_str(), e.what());
      throw;
    } catch (const std::exception& e) {
      // The device cannot be opened or started: refused like a bad parameter, so that `nodelet load` exits
      // non-zero and required="true" ends the stack (a half-started stack would wait for a loop that never runs).
      NODELET_FATAL("%s: refusing to start: %s", getName().c_str(), e.what());
      throw;
    }
  }

  void configure() {
    ros::NodeHandle& nh = getNodeHandle();
    // Parameters: mapped by ros_params.cpp, every rule in the config structs' validate(); a refusal throws
    // xystage_params::ParamError naming the key and its file.
    const DriverConfig config =
        loadDriverConfig(xystage_params::fetchParamTree(nh, getName()), xystage_params::relativeName(nh, getName()));
    loop_config_ = config.loop;
    diagnostic_period_ = config.publish.diagnostic_period;
    openDevice(config);

    // The loop is shared with the registry's weak handles; its deleter keeps the device it drives alive until
    // the last user (a controller mid-call while this nodelet unloads) lets go of it.
    const std::shared_ptr<Device> device = device_;
    loop_ = std::shared_ptr<SampleLoop>(new SampleLoop(*device_, loop_config_), [device](SampleLoop* l) { delete l; });
    startPublishing(config);
    if (loop_config_.pacing == Pacing::kLockstep && config.recorder_gate.max_lead > 0.0) {
      recorder_ = std::make_unique<RecorderFollower>(nh, config.recorder_gate, loop_config_.sample_period, *loop_,
                                                     getName());
    }
    controller_loss_ = std::make_unique<ControllerLossHandler>(config.exposure, loop_config_, getName());
    master_loss_ = std::make_unique<MasterLossHandler>(config.master_loss, getName(), [this] { stopLoop(); });
    commands_ = std::make_unique<DriverCommands>(nh, getPrivateNodeHandle(), config, *loop_, *device_,
                                                 *controller_loss_, *master_loss_, getName());
    diagnostics_ = std::make_unique<DriverDiagnostics>(
        nh, getPrivateNodeHandle(), getName(), device_->description(), diagnostic_period_,
        DiagnosedParts{config.backend, loop_config_, device_, loop_, controller_loss_.get(), master_loss_.get(),
                       commands_.get()});
    watch_timer_ = nh.createWallTimer(ros::WallDuration(ControllerLossHandler::kPeriod), [this](const ros::WallTimerEvent&) {
      master_loss_->poll(loop_.get());
      controller_loss_->poll(*loop_, *publisher_);
    });
    if (loop_config_.pacing == Pacing::kLockstep && loop_config_.lockstep_idle == LockstepIdle::kPause) {
      // A paused loop publishes nothing by itself (its state and blocks come from samples): on the wall clock.
      paused_timer_ = nh.createWallTimer(ros::WallDuration(kPausedStatePeriod), [this](const ros::WallTimerEvent&) {
        if (loop_->paused()) publisher_->publishWhilePaused();
      });
      NODELET_INFO("%s: lockstep_idle pause: the loop and /clock stop while nothing asks for loop time "
                   "(%s, std_msgs/Float64 in s, asks for some)",
                   getName().c_str(), getPrivateNodeHandle().resolveName("advance").c_str());
    }

    // Optional: in lockstep, hold the loop at sample 0 until someone subscribes to `samples` (a recorder
    // then gets every sample from index 0).
    if (config.lockstep_start_on_subscriber && loop_config_.pacing == Pacing::kLockstep) {
      NODELET_INFO("%s: lockstep loop waits for a subscriber on %s", getName().c_str(),
                   nh.resolveName("samples").c_str());
      start_timer_ = nh.createWallTimer(ros::WallDuration(0.01), [this, backend = config.backend](const ros::WallTimerEvent&) {
        if (publisher_->samplesSubscribers() == 0) return;
        start_timer_.stop();
        try {
          startLoop(backend);
        } catch (const std::exception& e) {
          // Too late to refuse the load: end the manager's process instead (stage.launch marks it required).
          diagnostics_->notStarted(e.what());
          NODELET_FATAL("%s: refusing to start: %s", getName().c_str(), e.what());
          ros::requestShutdown();
        }
      });
      return;
    }
    startLoop(config.backend);
  }

  void openDevice(const DriverConfig& config) {
    DeviceParameters device_params;
    device_params.backend = config.backend;
    device_params.simulator = config.simulator;
    device_params.comedi = config.comedi;
    std::string why;
    device_ = makeDevice(device_params, &why);
    if (!device_) throw std::runtime_error(why);
    if (!device_->open(&why)) throw std::runtime_error(why);
    NODELET_INFO("%s: device %s open", getName().c_str(), device_->description().c_str());
  }

  void startPublishing(const DriverConfig& config) {
    const DriverClock clock(loop_config_, config.publish.clock_period, getName());
    PublishConfig publish;
    const double ts = loop_config_.sample_period;
    publish.state_decimation = decimation(config.publish.state_rate, ts);
    publish.joint_decimation = decimation(config.publish.joint_state_rate, ts);
    publish.samples_per_block = config.publish.samples_per_block;
    publish.clock_decimation = clock.decimation();
    publish.frame_id = config.frame_id;
    publish.time_origin = clock.origin();
    for (const AuxInputConfig& aux : device_->auxInputs()) {
      publish.aux_names.push_back(aux.name);
      publish.aux_units.push_back(aux.unit);
    }
    // StageState.active_goal: asked of the controller attached to this loop (it owns that state).
    publisher_ = std::make_unique<RosSamplePublisher>(getNodeHandle(), publish, *loop_, [name = getName()](std::uint64_t index) {
      return LoopRegistry::instance().activeGoal(name, index);
    });
    loop_->addSampleObserver(publisher_.get());
  }

  void startLoop(const std::string& backend) {
    std::string why;
    std::vector<std::string> warnings;
    if (!loop_->start(&why, &warnings)) throw std::runtime_error("sample loop: " + why);
    for (const std::string& w : warnings) NODELET_WARN("%s: %s", getName().c_str(), w.c_str());
    LoopRegistry::instance().add(getName(), loop_);
    registered_ = true;
    NODELET_INFO("%s: %s loop at %.0f Hz (%s) registered as %s", getName().c_str(), pacingName(loop_config_.pacing),
                 1.0 / loop_config_.sample_period, backend.c_str(), getName().c_str());
  }

  void shutdown() {
    start_timer_.stop();
    if (diagnostics_) diagnostics_->stop();
    watch_timer_.stop();
    paused_timer_.stop();
    if (master_loss_) master_loss_->stop();
    if (registered_) LoopRegistry::instance().remove(getName(), loop_.get());
    registered_ = false;
    stopLoop();
    if (publisher_) {
      loop_->removeSampleObserver(publisher_.get());
      publisher_->flush();
    }
    if (device_) device_->close();
  }

  // Stop the loop (its stop ramp takes the outputs to rest); idempotent.
  void stopLoop() {
    if (loop_ && loop_->running()) {
      const AxisArray from = loop_->latestSample().command;
      loop_->stop();
      const AxisArray to = loop_->latestSample().command;
      // stderr as well: at roslaunch's Ctrl-C rosout may already be gone
      std::fprintf(stderr, "%s: stopped; output %.3f / %.3f V -> %.3f / %.3f V (stop/ramp_time %.3g s)\n",
                   getName().c_str(), from[0], from[1], to[0], to[1], loop_config_.stop_ramp_time);
    } else if (loop_) {
      loop_->stop();
    }
  }

  LoopConfig loop_config_;
  double diagnostic_period_ = 1.0;
  std::shared_ptr<Device> device_;
  std::shared_ptr<SampleLoop> loop_;  // owned here; the registry and the controller hold weak_ptrs
  std::unique_ptr<RosSamplePublisher> publisher_;
  std::unique_ptr<RecorderFollower> recorder_;
  std::unique_ptr<ControllerLossHandler> controller_loss_;
  std::unique_ptr<MasterLossHandler> master_loss_;
  std::unique_ptr<DriverCommands> commands_;
  std::unique_ptr<DriverDiagnostics> diagnostics_;
  ros::WallTimer start_timer_;
  ros::WallTimer watch_timer_;  // both loss handlers, every ControllerLossHandler::kPeriod s
  ros::WallTimer paused_timer_;  // the latest state and the last block while the lockstep loop pauses
  static constexpr double kPausedStatePeriod = 0.05;  // s (wall): 20 StageState a second while paused
  bool registered_ = false;
};

}  // namespace xystage_driver

PLUGINLIB_EXPORT_CLASS(xystage_driver::DriverNodelet, nodelet::Nodelet)
