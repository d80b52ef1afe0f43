// xystage_driver/DriverNodelet: owns the Device and the SampleLoop, registers the loop in the
// LoopRegistry under the nodelet's resolved name, and wires the ROS interface (topics, services,
// diagnostics). Parameters: config/driver.yaml (private), config/simulator.yaml (~simulator),
// config/plant.yaml (nominal_plant) and config/stage.yaml (stage) in the parent namespace (ros_params.h).
// Refused parameters make onInit() throw, which unloads the nodelet (nodelet's Loader::load catches it).
// What it exposes is deliberately small (docs/security.md): voltage_command is followed only with
// ~open_loop/enabled, ~inject_fault is advertised only with ~fault_injection/enabled, and a controller that goes
// away makes it hold (or ramp to rest) and, after ~controller_loss/shutdown_after s, shut the stack down.
// A lost ROS master (killed, restarted, unreachable) latches MASTER_LOST (the loop holds in its safe state) and,
// unless the master lists this node again within ~master_loss/shutdown_after s, ends the process with exit
// status 3 after ramping the outputs to rest (MasterWatch decides, RosMasterChecker checks on its own thread).
// (Over 400 lines: one nodelet's ROS wiring; the decisions live in ROS-free classes, ControllerWatch and
// MasterWatch among them.)
#include <atomic>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/connection_manager.h>
#include <ros/ros.h>
#include <ros/xmlrpc_manager.h>
#include <std_msgs/UInt64.h>

#include <xystage_msgs/InjectFault.h>
#include <xystage_msgs/ResetFault.h>
#include <xystage_msgs/VoltageCommand.h>

#include "xystage_driver/controller_watch.h"
#include "xystage_driver/device_factory.h"
#include "xystage_driver/loop_host.h"
#include "xystage_driver/loop_timing.h"
#include "xystage_driver/master_watch.h"
#include "xystage_driver/network_exposure.h"
#include "xystage_driver/ros_master_checker.h"
#include "xystage_driver/ros_params.h"
#include "xystage_driver/ros_sample_publisher.h"
#include "xystage_driver/sample_loop.h"
#include "xystage_params/ros_param_tree.h"

namespace xystage_driver {

namespace {
constexpr int kMasterLostExitStatus = 3;  // the manager's exit status after a lost master (docs/reliability.md)
}  // namespace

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
      // The device cannot be opened or started: the reason is logged and reported on /diagnostics.
      startup_error_ = e.what();
      NODELET_FATAL("%s: refusing to start: %s", getName().c_str(), e.what());
      setUpDiagnostics("unconfigured");
      return;
    }
  }

  /// Lockstep: the loop runs at most recorder_gate.max_lead ahead of `recorder/written_end` (RecordingGate).
  void followRecorder(const DriverConfig& config) {
    ros::NodeHandle& nh = getNodeHandle();
    const auto lead = static_cast<std::uint64_t>(std::llround(config.recorder_gate.max_lead / loop_config_.sample_period));
    recording_gate_ = std::make_shared<RecordingGate>(
        lead, static_cast<std::int64_t>(std::llround(config.recorder_gate.stall_timeout * 1e9)));
    loop_->followRecording(recording_gate_);
    recorder_sub_ = nh.subscribe<std_msgs::UInt64>(
        "recorder/written_end", 10, [gate = recording_gate_](const std_msgs::UInt64::ConstPtr& m) {
          gate->recorded(m->data, monotonicNanoseconds());
        });
    // A recorder that exits (record stopped, crashed) leaves no publisher: run free again.
    recorder_timer_ = nh.createWallTimer(ros::WallDuration(0.2), [this](const ros::WallTimerEvent&) {
      if (recorder_sub_.getNumPublishers() == 0) recording_gate_->recorderGone();
    });
    NODELET_INFO("%s: lockstep loop runs at most %g s of loop time ahead of %s (lockstep_recorder/max_lead)",
                 getName().c_str(), config.recorder_gate.max_lead, nh.resolveName("recorder/written_end").c_str());
  }

  void configure() {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    // Parameters: mapped by ros_params.cpp, every rule in the config structs' validate(); a refusal throws
    // xystage_params::ParamError naming the key and its file.
    const DriverConfig config =
        loadDriverConfig(xystage_params::fetchParamTree(nh, getName()), xystage_params::relativeName(nh, getName()));
    backend_ = config.backend;
    loop_config_ = config.loop;
    diagnostic_period_ = config.publish.diagnostic_period;
    DeviceParameters device_params;
    device_params.backend = backend_;
    device_params.simulator = config.simulator;
    device_params.comedi = config.comedi;

    PublishConfig publish;
    const double ts = loop_config_.sample_period;
    publish.state_decimation = decimation(config.publish.state_rate, ts);
    publish.joint_decimation = decimation(config.publish.joint_state_rate, ts);
    publish.samples_per_block = config.publish.samples_per_block;
    publish.clock_decimation = loop_config_.pacing == Pacing::kLockstep
                                   ? static_cast<std::uint32_t>(std::round(config.publish.clock_period / ts))
                                   : 0;
    publish.frame_id = config.frame_id;
    // Lockstep: loop time is sim time (the driver publishes /clock). Real time: wall-clock origin.
    publish.time_origin = loop_config_.pacing == Pacing::kLockstep ? ros::Time(0, 0) : ros::Time::now();
    if (loop_config_.pacing == Pacing::kLockstep && !ros::Time::isSimTime()) {
      NODELET_WARN(
          "%s: lockstep pacing publishes /clock, but use_sim_time is false: other nodes will not follow "
          "the simulated time (set /use_sim_time true)",
          getName().c_str());
    }

    std::string why;
    device_ = makeDevice(device_params, &why);
    if (!device_) throw std::runtime_error(why);
    if (!device_->open(&why)) throw std::runtime_error(why);
    NODELET_INFO("%s: device %s open", getName().c_str(), device_->description().c_str());

    // The loop is shared with the registry's weak handles; its deleter keeps the device it drives alive until
    // the last user (a controller mid-call while this nodelet unloads) lets go of it.
    const std::shared_ptr<Device> device = device_;
    loop_ = std::shared_ptr<SampleLoop>(new SampleLoop(*device_, loop_config_), [device](SampleLoop* l) { delete l; });
    // StageState.active_goal: asked of the controller attached to this loop (it owns that state).
    publisher_ = std::make_unique<RosSamplePublisher>(nh, publish, *loop_, [name = getName()](std::uint64_t index) {
      return LoopRegistry::instance().activeGoal(name, index);
    });
    loop_->addSampleObserver(publisher_.get());
    if (loop_config_.pacing == Pacing::kLockstep && config.recorder_gate.max_lead > 0.0) followRecorder(config);

    useExposure(config.exposure);
    master_watch_ = std::make_unique<MasterWatch>(config.master_loss);
    master_checker_ = std::make_unique<RosMasterChecker>(config.master_loss.check_period);
    // Subscribed either way: refused commands are counted and warned about, not silently dropped.
    command_sub_ = nh.subscribe("voltage_command", 10, &DriverNodelet::onVoltageCommand, this);
    reset_srv_ = pnh.advertiseService("reset_fault", &DriverNodelet::onResetFault, this);
    if (fault_injection_) inject_srv_ = pnh.advertiseService("inject_fault", &DriverNodelet::onInjectFault, this);
    NODELET_INFO("%s: open-loop voltage_command %s; inject_fault %s", getName().c_str(),
                 open_loop_ ? "ENABLED (~open_loop/enabled)" : "refused", fault_injection_ ? "advertised" : "off");
    setUpDiagnostics(device_->description());
    watch_timer_ = nh.createWallTimer(ros::WallDuration(kWatchPeriod), [this](const ros::WallTimerEvent&) { watch(); });

    // Optional: in lockstep, hold the loop at sample 0 until someone subscribes to `samples` (a recorder
    // then gets every sample from index 0).
    if (config.lockstep_start_on_subscriber && loop_config_.pacing == Pacing::kLockstep) {
      NODELET_INFO("%s: lockstep loop waits for a subscriber on %s", getName().c_str(),
                   nh.resolveName("samples").c_str());
      start_timer_ = nh.createWallTimer(ros::WallDuration(0.01), [this](const ros::WallTimerEvent&) {
        if (publisher_->samplesSubscribers() == 0) return;
        start_timer_.stop();
        try {
          startLoop();
        } catch (const std::exception& e) {
          startup_error_ = e.what();
          NODELET_FATAL("%s: %s", getName().c_str(), e.what());
        }
      });
      return;
    }
    startLoop();
  }

  void useExposure(const ExposureConfig& e) {
    open_loop_ = e.open_loop_enabled;
    fault_injection_ = e.fault_injection_enabled;
    ControllerLossConfig c;
    c.ramp_to_rest = e.controller_loss_action == "ramp";
    c.ramp_time = loop_config_.stop_ramp_time;
    c.rest_voltage = loop_config_.rest_voltage;
    c.shutdown_after = e.controller_loss_shutdown_after;
    watch_ = std::make_unique<ControllerWatch>(c);
  }

  // Wall timer (a ROS thread): notices a controller that went away, holds or ramps, shuts the stack down.
  void watch() {
    watchMaster();
    if (!loop_ || !loop_->running() || !watch_) return;
    const Sample s = loop_->latestSample();
    const double wall = ros::WallTime::now().toSec();
    const ControllerLossConfig& c = watch_->config();
    switch (watch_->poll(loop_->controllerAttached(), wall, s.time, s.command)) {
      case ControllerWatch::Event::kLost:
        publisher_->setStateFlags(fault::kControllerLost);
        {
          char then[96] = "";
          if (c.shutdown_after > 0.0) {
            std::snprintf(then, sizeof then, "; the stack shuts down in %.1f s unless a controller attaches",
                          c.shutdown_after);
          }
          NODELET_ERROR(
              "%s: the control law detached while the driver runs (controller unloaded?); output %s from "
              "%.3f / %.3f V%s",
              getName().c_str(), c.ramp_to_rest ? "ramps to rest" : "held", s.command[0], s.command[1], then);
        }
        break;
      case ControllerWatch::Event::kReturned:
        publisher_->setStateFlags(0);
        NODELET_INFO("%s: a control law is attached again", getName().c_str());
        break;
      case ControllerWatch::Event::kShutdown:
        NODELET_FATAL(
            "%s: no control law attached for %.1f s (~controller_loss/shutdown_after): shutting the "
            "stack down",
            getName().c_str(), c.shutdown_after);
        std::fprintf(stderr, "%s: no control law attached for %.1f s: shutting the stack down\n", getName().c_str(),
                     c.shutdown_after);
        ros::requestShutdown();  // the manager process ends; stage.launch marks it required
        break;
      case ControllerWatch::Event::kNone:
        break;
    }
    // The driver's own command, through the open-loop hand-off (the loop follows commands newer than the detach).
    if (watch_->lost() && c.ramp_to_rest && !ramp_done_) {
      std::string why;
      loop_->setVoltageCommand(watch_->rampCommand(s.time), &why);
      ramp_done_ = watch_->rampDone(s.time);
    }
    if (!watch_->lost()) ramp_done_ = false;
  }

  // Wall timer: the ROS master lost (killed, restarted, unreachable) -> MASTER_LOST latched, the loop holds;
  // back with our registration -> the stack stays (reset_fault clears the hold); not back within
  // ~master_loss/shutdown_after -> outputs to rest, exit status 3 (roscpp cannot re-register: docs/reliability.md).
  void watchMaster() {
    if (!master_watch_ || !master_checker_ || master_shutdown_) return;
    const MasterLossConfig& c = master_watch_->config();
    const std::string uri = RosMasterChecker::masterUri();
    const std::string node = RosMasterChecker::nodeName();
    switch (master_watch_->poll(master_checker_->probe(), ros::WallTime::now().toSec())) {
      case MasterWatch::Event::kLost: {
        std::string why = "the loop does not run";
        const bool held = loop_ && loop_->running() && loop_->latchFault(fault::kMasterLost, &why);
        const std::string what = held ? "output held (MASTER_LOST, safe state; the goal in flight is aborted)"
                                      : "the output could not be held: " + why;
        NODELET_ERROR("%s: lost the ROS master %s: it %s; %s; the stack shuts down in %.1f s unless the master "
                      "lists %s again",
                      getName().c_str(), uri.c_str(), describeMasterCheck(master_watch_->cause()), what.c_str(),
                      c.shutdown_after, node.c_str());
        break;
      }
      case MasterWatch::Event::kReturned:
        NODELET_WARN("%s: the ROS master %s lists %s again; the loop holds (MASTER_LOST) until %s/reset_fault",
                     getName().c_str(), uri.c_str(), node.c_str(), getName().c_str());
        break;
      case MasterWatch::Event::kShutdown: {
        master_shutdown_ = true;
        char message[512];
        std::snprintf(message, sizeof message,
                      "%s: the ROS master %s %s for %.1f s (~master_loss/shutdown_after; first it %s). roscpp does "
                      "not re-register with a restarted master, so no client could find or stop this stack: "
                      "outputs to rest, shutting the stack down (exit status %d)",
                      getName().c_str(), uri.c_str(), describeMasterCheck(master_watch_->cause()), c.shutdown_after,
                      describeMasterCheck(master_watch_->firstCause()), kMasterLostExitStatus);
        NODELET_FATAL("%s", message);
        std::fprintf(stderr, "%s\n", message);
        stopLoop();  // the outputs first, whatever roscpp's shutdown then does with the master
        exitWithStatusOnShutdown(kMasterLostExitStatus);
        ros::requestShutdown();  // the manager process ends; stage.launch marks it required
        break;
      }
      case MasterWatch::Event::kNone:
        break;
    }
  }

  void startLoop() {
    std::string why;
    std::vector<std::string> warnings;
    if (!loop_->start(&why, &warnings)) throw std::runtime_error("sample loop: " + why);
    for (const std::string& w : warnings) NODELET_WARN("%s: %s", getName().c_str(), w.c_str());
    LoopRegistry::instance().add(getName(), loop_);
    registered_ = true;
    NODELET_INFO("%s: %s loop at %.0f Hz (%s) registered as %s", getName().c_str(), pacingName(loop_config_.pacing),
                 1.0 / loop_config_.sample_period, backend_.c_str(), getName().c_str());
  }

  void setUpDiagnostics(const std::string& hardware_id) {
    updater_ = std::make_unique<diagnostic_updater::Updater>(getNodeHandle(), getPrivateNodeHandle(), getName());
    updater_->setHardwareID(hardware_id);
    updater_->add("sample loop", this, &DriverNodelet::diagnose);
    exposure_ = std::make_unique<NetworkExposureCheck>(ros::this_node::getName(),
                                                       ros::XMLRPCManager::instance()->getServerPort(),
                                                       ros::ConnectionManager::instance()->getTCPPort());
    const NetworkExposure found = exposure_->check();
    if (found.exposed) {
      NODELET_WARN("%s", found.line.c_str());  // another host can reach this process: docs/security.md
    } else {
      NODELET_INFO("%s", found.line.c_str());
    }
    last_diag_wall_ = ros::WallTime::now();
    diag_timer_ = getNodeHandle().createWallTimer(ros::WallDuration(diagnostic_period_),
                                                  [this](const ros::WallTimerEvent&) { updateDiagnostics(); });
  }

  void updateDiagnostics() { updater_->force_update(); }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
    if (exposure_) status.add("network exposure", exposure_->check().line);  // re-read: stage_firewall may have run
    if (!loop_ || !startup_error_.empty()) {
      status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "not started: " + startup_error_);
      return;
    }
    if (!loop_->running()) {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK,
                     "waiting for a subscriber on samples to start the lockstep loop");
      return;
    }
    const LoopStatistics stats = loop_->statistics();
    const TimingStatistics timing = loop_->timing();
    const SafetyCounters safety = loop_->safetyCounters();
    const ros::WallTime now = ros::WallTime::now();
    const double wall = (now - last_diag_wall_).toSec();
    const double rate = wall > 0.0 ? (stats.samples - last_diag_samples_) / wall : 0.0;
    const std::uint64_t new_misses = stats.missed_deadlines - last_diag_misses_;
    const std::uint64_t new_lost = stats.lost_samples - last_diag_lost_;
    last_diag_wall_ = now;
    last_diag_samples_ = stats.samples;
    last_diag_misses_ = stats.missed_deadlines;
    last_diag_lost_ = stats.lost_samples;

    const bool safe = (stats.fault_flags & fault::kSafeState) != 0;
    // Each entry into the safe state is logged once (the loop counts them): also one that came after a reset
    // between two of these 1 s ticks, which an edge of the SAFE_STATE flag would not show.
    if (safe && safety.faults != reported_safe_entries_) {
      // a device error names its channel (the backend's account, e.g. comedi's subdevice and channel)
      const std::string detail = (stats.fault_flags & fault::kDeviceError) && device_ ? device_->takeIoErrorDetail() : "";
      const std::string suffix = detail.empty() ? "" : ": " + detail;
      NODELET_ERROR("%s: loop entered its safe state (%s)%s; output held; call %s/reset_fault to recover",
                    getName().c_str(), describeFaultFlags(stats.fault_flags).c_str(), suffix.c_str(),
                    getName().c_str());
    }
    if (safe) reported_safe_entries_ = safety.faults;
    const bool lost = watch_ && watch_->lost();
    if (master_watch_) {
      status.add("ROS master", RosMasterChecker::masterUri() + (master_watch_->lost()
                                                                    ? std::string(" lost: it ") +
                                                                          describeMasterCheck(master_watch_->cause())
                                                                    : std::string(" lists ") +
                                                                          RosMasterChecker::nodeName()));
    }
    if (safe) {
      status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "safe state: " + describeFaultFlags(stats.fault_flags));
    } else if (lost) {
      char since[64];
      const std::time_t t = static_cast<std::time_t>(watch_->lostSinceWall());
      std::strftime(since, sizeof since, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
      status.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                     std::string("no control law attached since ") + since + " (controller gone); output " +
                         (watch_->config().ramp_to_rest ? "ramped to rest" : "held"));
    } else if (new_lost > 0) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     std::to_string(new_lost) + " samples lost in the hand-off");
    } else if (new_misses > 0) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, std::to_string(new_misses) + " deadlines missed");
    } else {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, "running");
    }
    status.add("backend", backend_);
    status.add("pacing", pacingName(loop_config_.pacing));
    status.add("sample rate (Hz, measured, wall clock)", rate);
    status.add("sample period (s, nominal)", stats.sample_period);
    status.add("samples", stats.samples);
    status.add("loop time (s)", stats.time);
    status.add("missed deadlines", stats.missed_deadlines);
    status.add("lost samples", stats.lost_samples);
    status.add("skipped samples", stats.skipped_samples);
    status.add("fault flags", describeFaultFlags(stats.fault_flags));
    status.add("saturated samples x", safety.saturated[kAxisX]);
    status.add("saturated samples y", safety.saturated[kAxisY]);
    status.add("slew-limited samples", safety.slew_limited);
    status.add("safe-state entries", safety.faults);
    status.add("control law attached", loop_->controllerAttached());
    status.add("open-loop commands", open_loop_ ? "enabled" : "refused");
    status.add("refused voltage commands", refused_commands_.load(std::memory_order_relaxed));
    status.add("fault injection", fault_injection_ ? "advertised" : "off");
    if (loop_config_.pacing == Pacing::kRealtime) {
      status.add("period mean (s)", timing.period_mean);
      status.add("period jitter (s, std)", timing.period_jitter);
      status.add("period error max (s)", timing.period_error_max);
      status.add("wake-up latency p50 (s)", timing.latency_p50);
      status.add("wake-up latency p99 (s)", timing.latency_p99);
      status.add("wake-up latency max (s)", timing.latency_max);
      status.add("cycle execution max (s)", timing.execution_max);
      status.add("on missed deadline", missedDeadlinePolicyName(loop_config_.on_missed_deadline));
      status.add("drift, wall time - loop time (s)", timing.drift);
      status.add("SCHED_FIFO", timing.sched_fifo);
      status.add("memory locked", timing.memory_locked);
    }
  }

  void onVoltageCommand(const xystage_msgs::VoltageCommand::ConstPtr& msg) {
    if (!open_loop_) {
      refused_commands_.fetch_add(1, std::memory_order_relaxed);
      NODELET_WARN_THROTTLE(1.0,
                            "%s: voltage_command refused: open-loop commands are off (set %s true, launch arg "
                            "open_loop:=true); %llu refused so far",
                            getName().c_str(), getPrivateNodeHandle().resolveName("open_loop/enabled").c_str(),
                            static_cast<unsigned long long>(refused_commands_.load(std::memory_order_relaxed)));
      return;
    }
    if (watch_ && watch_->lost()) {
      refused_commands_.fetch_add(1, std::memory_order_relaxed);
      NODELET_WARN_THROTTLE(1.0, "%s: voltage_command refused: the controller went away; the output stays held",
                            getName().c_str());
      return;
    }
    const AxisArray v{msg->voltage[0], msg->voltage[1]};
    std::string why;
    if (!loop_->setVoltageCommand(v, &why)) {
      NODELET_WARN_THROTTLE(1.0, "%s: voltage_command ignored: %s", getName().c_str(), why.c_str());
      return;
    }
    for (int a = 0; a < kAxisCount; ++a) {
      if (v[a] < loop_config_.safety.voltage_min[a] || v[a] > loop_config_.safety.voltage_max[a]) {
        NODELET_WARN_THROTTLE(1.0, "%s: voltage_command %.3f V on %s is outside [%.1f, %.1f] V: clamped",
                              getName().c_str(), v[a], a == kAxisX ? "X" : "Y", loop_config_.safety.voltage_min[a],
                              loop_config_.safety.voltage_max[a]);
      }
    }
    if (loop_->statistics().fault_flags & fault::kSafeState) {
      NODELET_WARN_THROTTLE(1.0, "%s: voltage_command stored, but the loop holds its safe state until reset_fault",
                            getName().c_str());
    }
  }

  bool onResetFault(xystage_msgs::ResetFault::Request&, xystage_msgs::ResetFault::Response& res) {
    if (master_watch_ && master_watch_->lost()) {
      res.success = false;
      res.message = "fault still present: the ROS master " + RosMasterChecker::masterUri() + " " +
                    describeMasterCheck(master_watch_->cause()) + " (MASTER_LOST)";
      NODELET_INFO("%s: reset_fault: %s", getName().c_str(), res.message.c_str());
      return true;
    }
    std::string why;
    std::uint32_t cleared = 0;
    res.success = loop_->resetFault(&why, &cleared);
    // The device's account of the errors it had while the fault was present ends with it: a later DEVICE_ERROR
    // names its own call and channel, not one that failed before this reset.
    if (res.success && device_) device_->takeIoErrorDetail();
    res.cleared_flags = cleared;
    res.message = res.success ? "cleared " + describeFaultFlags(cleared) : why;
    NODELET_INFO("%s: reset_fault: %s", getName().c_str(), res.message.c_str());
    return true;
  }

  bool onInjectFault(xystage_msgs::InjectFault::Request& req, xystage_msgs::InjectFault::Response& res) {
    res.success = false;
    if (backend_ != "simulator") {
      res.message = "fault injection is refused on the '" + backend_ + "' hardware backend";
      return true;
    }
    if (req.fault > xystage_msgs::InjectFault::Request::LOOP_OVERRUN) {
      res.message = "unknown fault " + std::to_string(req.fault);
      return true;
    }
    if (req.axis > 1) {
      res.message = "axis must be 0 (X) or 1 (Y), got " + std::to_string(req.axis);
      return true;
    }
    if (!std::isfinite(req.duration) || req.duration < 0.0 || !std::isfinite(req.value)) {
      res.message = "duration must be >= 0 s and value finite";
      return true;
    }
    FaultInjection f;
    f.kind = static_cast<FaultKind>(req.fault);
    f.axis = req.axis;
    f.value = req.value;
    f.duration_samples = static_cast<std::uint64_t>(std::llround(req.duration / loop_config_.sample_period));
    if (req.duration > 0.0 && f.duration_samples == 0) f.duration_samples = 1;
    std::string why;
    res.success = device_->injectFault(f, &why);  // the simulator is wrapped in a FaultInjectingDevice
    res.message = res.success ? "injected" : why;
    NODELET_INFO("%s: inject_fault %d on axis %d: %s", getName().c_str(), req.fault, req.axis, res.message.c_str());
    return true;
  }

  void shutdown() {
    start_timer_.stop();
    diag_timer_.stop();
    watch_timer_.stop();
    master_checker_.reset();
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

  std::string backend_;
  std::string startup_error_;
  LoopConfig loop_config_;
  double diagnostic_period_ = 1.0;
  std::shared_ptr<Device> device_;
  std::shared_ptr<SampleLoop> loop_;  // owned here; the registry and the controller hold weak_ptrs
  std::unique_ptr<RosSamplePublisher> publisher_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<NetworkExposureCheck> exposure_;
  ros::Subscriber command_sub_;
  std::shared_ptr<RecordingGate> recording_gate_;  // lockstep: the recorder's progress, read by the pacer
  ros::Subscriber recorder_sub_;
  ros::WallTimer recorder_timer_;
  ros::ServiceServer reset_srv_, inject_srv_;
  ros::WallTimer diag_timer_;
  ros::WallTimer start_timer_;
  ros::WallTimer watch_timer_;
  static constexpr double kWatchPeriod = 0.002;  // s: also the step of the rest ramp after a controller loss
  std::unique_ptr<ControllerWatch> watch_;
  std::unique_ptr<MasterWatch> master_watch_;
  std::unique_ptr<RosMasterChecker> master_checker_;
  bool master_shutdown_ = false;
  bool ramp_done_ = false;
  bool open_loop_ = false;
  bool fault_injection_ = false;
  std::atomic<std::uint64_t> refused_commands_{0};
  ros::WallTime last_diag_wall_;
  std::uint64_t last_diag_samples_ = 0, last_diag_misses_ = 0, last_diag_lost_ = 0;
  std::uint64_t reported_safe_entries_ = 0;  ///< SafetyCounters::faults when the safe state was last logged
  bool registered_ = false;
};

}  // namespace xystage_driver

PLUGINLIB_EXPORT_CLASS(xystage_driver::DriverNodelet, nodelet::Nodelet)
