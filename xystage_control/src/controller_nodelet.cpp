// xystage_control/ControllerNodelet: the thin ROS wrapper of the controller. Loaded into the driver's nodelet
// manager, it finds the driver's LoopHost in xystage_driver::LoopRegistry, attaches a TrajectoryControlLaw to the
// 20 kHz loop, serves the Trajectory action (/xystage/trajectory) and takes gains from dynamic_reconfigure.
// Everything numeric lives in xystage_control_core; this file only converts parameters and messages.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <dynamic_reconfigure/server.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include "single_goal_server.h"
#include "xystage_control/GainsConfig.h"
#include "xystage_control/loop_design.h"
#include "xystage_control/move_monitor.h"
#include "xystage_control/simulated_session.h"
#include "xystage_control/trajectory_control_law.h"
#include "xystage_driver/loop_host.h"
#include "xystage_driver/sample_loop.h"
#include "xystage_msgs/TrajectoryAction.h"

namespace xystage_control {
namespace {

using TrajectoryServer = SingleGoalServer<xystage_msgs::TrajectoryAction>;
using GoalHandle = TrajectoryServer::GoalHandle;
using Result = xystage_msgs::TrajectoryResult;

/// A required parameter: missing or of the wrong type is an error naming the full parameter name.
template <class T>
T required(const ros::NodeHandle& nh, const std::string& name) {
  T value;
  if (!nh.getParam(name, value)) {
    throw std::runtime_error("missing or malformed required parameter " + nh.resolveName(name));
  }
  return value;
}

/// An optional parameter: its default when absent, logged with the value used.
/// Present but of the wrong type (a string for a gain, 5.0 for a count) is an error naming the parameter,
/// never a silent fall-back to the default.
template <class T>
T optional(const ros::NodeHandle& nh, const std::string& name, const T& fallback, bool* given = nullptr) {
  T value;
  const bool found = nh.getParam(name, value);
  if (given != nullptr) *given = found;
  if (!found && nh.hasParam(name)) {
    throw std::runtime_error("parameter " + nh.resolveName(name) + " has the wrong type (expected " +
                             (std::is_same<T, std::string>::value ? "a string"
                              : std::is_same<T, int>::value   ? "an integer"
                                                              : "a number") + ")");
  }
  if (!found) value = fallback;
  return value;
}

/// A list of numbers. YAML 1.1 (PyYAML, rosparam) reads an exponent without a sign, such as 3.206e4 in
/// config/plant.yaml, as a string; such entries are accepted when the whole string is a number.
std::vector<double> numberList(const ros::NodeHandle& nh, const std::string& name) {
  XmlRpc::XmlRpcValue list;
  if (!nh.getParam(name, list)) throw std::runtime_error("missing required parameter " + nh.resolveName(name));
  if (list.getType() != XmlRpc::XmlRpcValue::TypeArray) {
    throw std::runtime_error("parameter " + nh.resolveName(name) + " must be a list of numbers");
  }
  std::vector<double> values;
  for (int i = 0; i < list.size(); ++i) {
    XmlRpc::XmlRpcValue& v = list[i];
    switch (v.getType()) {
      case XmlRpc::XmlRpcValue::TypeDouble: values.push_back(static_cast<double>(v)); break;
      case XmlRpc::XmlRpcValue::TypeInt: values.push_back(static_cast<int>(v)); break;
      case XmlRpc::XmlRpcValue::TypeString: {
        const std::string text = static_cast<std::string>(v);
        std::size_t used = 0;
        double number = 0.0;
        try {
          number = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size()) {
          throw std::runtime_error("parameter " + nh.resolveName(name) + "[" + std::to_string(i) + "] is not a number: '" + text + "'");
        }
        values.push_back(number);
        break;
      }
      default:
        throw std::runtime_error("parameter " + nh.resolveName(name) + "[" + std::to_string(i) + "] is not a number");
    }
  }
  return values;
}

AxisArray axisPair(const ros::NodeHandle& nh, const std::string& name) {
  const std::vector<double> v = numberList(nh, name);
  if (v.size() != 2 || !std::isfinite(v[0]) || !std::isfinite(v[1])) {
    throw std::runtime_error("parameter " + nh.resolveName(name) + " must be a list of two finite numbers [x, y]");
  }
  return {v[0], v[1]};
}

xystage_driver::TransferFunction plantFromParameters(const ros::NodeHandle& nh, const std::string& axis) {
  const std::string base = "nominal_plant/" + axis;
  try {
    return xystage_driver::TransferFunction(numberList(nh, base + "/numerator"), numberList(nh, base + "/denominator"));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("parameter " + nh.resolveName(base) + ": " + e.what());
  }
}

const char* const kAxisNames[2] = {"x", "y"};

}  // namespace

class ControllerNodelet : public nodelet::Nodelet {
 public:
  ~ControllerNodelet() override { shutdown(); }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();          // /xystage
    ros::NodeHandle& pnh = getPrivateNodeHandle();  // /xystage/controller
    try {
      loadConfiguration(nh, pnh);
    } catch (const std::exception& e) {
      // Rethrown: nodelet's loader unloads a nodelet whose onInit() throws, `nodelet load` exits non-zero.
      NODELET_FATAL("controller: refusing to start: %s", e.what());
      throw;
    }
    loop_name_ = optional<std::string>(pnh, "loop", nh.resolveName("driver"));
    NODELET_INFO("controller: looking for the sample loop '%s' (param %s)", loop_name_.c_str(),
                 pnh.resolveName("loop").c_str());
    server_ = std::make_unique<TrajectoryServer>(nh, "trajectory", [this](GoalHandle& goal) { execute(goal); });
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<GainsConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback([this](GainsConfig& config, uint32_t level) { reconfigure(config, level); });
    attach_timer_ = nh.createWallTimer(ros::WallDuration(0.1), &ControllerNodelet::tryAttach, this);
  }

  void loadConfiguration(const ros::NodeHandle& nh, const ros::NodeHandle& pnh) {
    ts_ = required<double>(nh, "nominal_plant/sample_period");
    if (!(ts_ > 0.0)) throw std::runtime_error("parameter " + nh.resolveName("nominal_plant/sample_period") + " must be > 0 s");
    const std::array<xystage_driver::TransferFunction, 2> nominal{plantFromParameters(nh, "x"), plantFromParameters(nh, "y")};

    TrajectorySettings s;
    s.sample_period = ts_;
    s.travel_min = axisPair(nh, "stage/travel_min");
    s.travel_max = axisPair(nh, "stage/travel_max");
    s.voltage_min = axisPair(nh, "stage/voltage_min");
    s.voltage_max = axisPair(nh, "stage/voltage_max");
    const ros::NodeHandle t(pnh, "trajectory");
    s.voltage_headroom = optional(t, "voltage_headroom", s.voltage_headroom);
    s.max_frequency = optional(t, "max_frequency", s.max_frequency);
    s.max_harmonic_frequency = optional(t, "max_harmonic_frequency", s.max_harmonic_frequency);
    s.max_duration = optional(t, "max_duration", s.max_duration);
    s.default_step_duration = optional(t, "default_step_duration", s.default_step_duration);
    s.default_cycles = optional(t, "default_cycles", static_cast<int>(s.default_cycles));
    s.default_settling_cycles = optional(t, "default_settling_cycles", static_cast<int>(s.default_settling_cycles));
    s.min_settling_time = optional(t, "min_settling_time", s.min_settling_time);
    s.default_harmonics = optional(t, "default_harmonics", static_cast<int>(s.default_harmonics));
    s.approach_speed = optional(t, "approach_speed", s.approach_speed);
    s.min_approach_time = optional(t, "min_approach_time", s.min_approach_time);
    s.step_pre_hold = optional(t, "step_pre_hold", s.step_pre_hold);
    try {
      builder_ = std::make_unique<TrajectoryBuilder>(
          s, std::array<InverseModel, 2>{InverseModel(nominal[0], ts_), InverseModel(nominal[1], ts_)});
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("parameters under ") + t.getNamespace() + ": " + e.what());
    }
    max_following_error_ = optional(t, "max_following_error", 5.0e-6);
    if (!(max_following_error_ >= 0.0) || !std::isfinite(max_following_error_)) {
      throw std::runtime_error("parameter " + t.resolveName("max_following_error") + " must be >= 0 m (0 = off)");
    }
    feedback_period_ = optional(pnh, "feedback_period", 0.1);
    if (!(feedback_period_ > 0.0) || feedback_period_ > 10.0) {
      throw std::runtime_error("parameter " + pnh.resolveName("feedback_period") + " must be in (0, 10] s");
    }
    loop_timeout_ = optional(pnh, "loop_timeout", 10.0);

    // Gains: the design rule on the nominal plant, unless a gain is given explicitly in controller.yaml.
    GainDesign design;
    const ros::NodeHandle d(pnh, "gain_design");
    design.crossover_frequency = optional(d, "crossover_frequency", design.crossover_frequency);
    design.phase_margin = optional(d, "phase_margin", design.phase_margin);
    if (!(design.crossover_frequency > 0.0) || !(design.crossover_frequency < 0.5 / ts_)) {
      throw std::runtime_error("parameter " + d.resolveName("crossover_frequency") + " must be in (0, " +
                               std::to_string(0.5 / ts_) + ") Hz, below the loop's Nyquist frequency");
    }
    if (!(design.phase_margin > 0.0) || !(design.phase_margin < 90.0)) {
      throw std::runtime_error("parameter " + d.resolveName("phase_margin") + " must be in (0, 90) deg (a PI has less than 90)");
    }
    design.output_min = std::min(s.voltage_min[0], s.voltage_min[1]);
    design.output_max = std::max(s.voltage_max[0], s.voltage_max[1]);
    PidParameterSet derived;
    try {
      derived = defaultGainSet(nominal, ts_, design);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("parameters under ") + d.getNamespace() + ": " + e.what());
    }
    for (int a = 0; a < 2; ++a) {
      const ros::NodeHandle ax(pnh, kAxisNames[a]);
      PidGains g = derived[a].gains;
      g.output_min = s.voltage_min[a];
      g.output_max = s.voltage_max[a];
      bool kp_given = false, ki_given = false;
      g.kp = optional(ax, "kp", g.kp, &kp_given);
      g.ki = optional(ax, "ki", g.ki, &ki_given);
      g.kd = optional(ax, "kd", g.kd);
      g.derivative_filter_time = optional(ax, "derivative_filter_time", g.derivative_filter_time);
      const std::string aw = optional<std::string>(ax, "anti_windup", "conditional_integration");
      if (aw == "conditional_integration") g.anti_windup = AntiWindup::kConditionalIntegration;
      else if (aw == "back_calculation") g.anti_windup = AntiWindup::kBackCalculation;
      else throw std::runtime_error("parameter " + ax.resolveName("anti_windup") + " must be back_calculation or conditional_integration, got '" + aw + "'");
      g.tracking_time = optional(ax, "tracking_time", g.tracking_time);
      for (int n = 0; n < kMaxNotches; ++n) {
        const ros::NodeHandle notch(ax, "notch" + std::to_string(n + 1));
        g.notches[n].frequency = optional(notch, "frequency", 0.0);
        g.notches[n].width = optional(notch, "width", 50.0);
        g.notches[n].depth = optional(notch, "depth", 0.0);
      }
      try {
        gains_[a] = PidParameters::make(g, ts_);
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error("parameters under " + ax.getNamespace() + ": " + e.what());
      }
      const LoopMargins m = computeMargins(gains_[a], builder_->inverse(a).discretePlant(), ts_);
      NODELET_INFO("controller %s axis: kp %.4g V/m (%s), ki %.4g V/(m s) (%s), kd %.3g V s/m; on the nominal plant: "
                   "crossover %.1f Hz, phase margin %.1f deg, gain margin %.1f dB",
                   kAxisNames[a], g.kp, kp_given ? "from YAML" : "derived", g.ki, ki_given ? "from YAML" : "derived", g.kd,
                   m.crossover_frequency, m.phase_margin, m.gain_margin);
      // Seed dynamic_reconfigure with the values in use.
      const std::string p = kAxisNames[a];
      pnh.setParam(p + "_kp", g.kp);
      pnh.setParam(p + "_ki", g.ki);
      pnh.setParam(p + "_kd", g.kd);
      pnh.setParam(p + "_derivative_filter_time", g.derivative_filter_time);
      pnh.setParam(p + "_anti_windup", static_cast<int>(g.anti_windup));
      pnh.setParam(p + "_tracking_time", g.tracking_time);
      for (int n = 0; n < kMaxNotches; ++n) {
        const std::string q = p + "_notch" + std::to_string(n + 1);
        pnh.setParam(q + "_frequency", g.notches[n].frequency);
        pnh.setParam(q + "_width", g.notches[n].width);
        pnh.setParam(q + "_depth", g.notches[n].depth);
      }
    }
    // FEEDBACK start mode: after attaching, and after every fault reset, the stage is held in closed loop where it is.
    law_ = std::make_unique<TrajectoryControlLaw>(gains_, AxisArray{builder_->inverse(0).dcGain(), builder_->inverse(1).dcGain()},
                                                  xystage_driver::ControllerMode::kFeedback);
  }

  void tryAttach(const ros::WallTimerEvent&) {
    if (attached_) return;
    xystage_driver::LoopHost* host = xystage_driver::LoopRegistry::instance().find(loop_name_);
    if (host == nullptr) {
      waited_ += 0.1;
      if (waited_ >= loop_timeout_) {
        NODELET_ERROR_THROTTLE(10.0, "controller: no sample loop '%s' registered in this process after %.0f s; is the "
                                     "driver nodelet loaded into the same manager? (param %s)",
                               loop_name_.c_str(), waited_, getPrivateNodeHandle().resolveName("loop").c_str());
      }
      return;
    }
    if (std::abs(host->samplePeriod() - ts_) > 1e-12) {
      NODELET_ERROR_THROTTLE(10.0, "controller: the loop runs at %.3g s but the nominal plant was identified for %.3g s",
                             host->samplePeriod(), ts_);
      return;
    }
    host->addSampleObserver(&monitor_);
    std::string why;
    if (!host->attachController(law_.get(), &why)) {
      host->removeSampleObserver(&monitor_);
      NODELET_ERROR_THROTTLE(5.0, "controller: cannot attach to '%s': %s", loop_name_.c_str(), why.c_str());
      return;
    }
    host_ = host;
    attached_ = true;
    attach_timer_.stop();
    server_->start();
    NODELET_INFO("controller: attached to '%s', holding position in FEEDBACK; action server %s ready", loop_name_.c_str(),
                 getNodeHandle().resolveName("trajectory").c_str());
  }

  void shutdown() {
    if (server_) server_->shutdown();
    if (attached_ && xystage_driver::LoopRegistry::instance().find(loop_name_) == host_) {
      host_->detachController(law_.get());
      host_->removeSampleObserver(&monitor_);
    }
    attached_ = false;
  }

  void reconfigure(GainsConfig& c, uint32_t) {
    if (!law_) return;
    auto axis = [&](int a) {
      PidGains g = gains_[a].gains;
      const bool x = a == 0;
      g.kp = x ? c.x_kp : c.y_kp;
      g.ki = x ? c.x_ki : c.y_ki;
      g.kd = x ? c.x_kd : c.y_kd;
      g.derivative_filter_time = x ? c.x_derivative_filter_time : c.y_derivative_filter_time;
      g.anti_windup = static_cast<AntiWindup>(x ? c.x_anti_windup : c.y_anti_windup);
      g.tracking_time = x ? c.x_tracking_time : c.y_tracking_time;
      g.notches[0] = {x ? c.x_notch1_frequency : c.y_notch1_frequency, x ? c.x_notch1_width : c.y_notch1_width,
                      x ? c.x_notch1_depth : c.y_notch1_depth};
      g.notches[1] = {x ? c.x_notch2_frequency : c.y_notch2_frequency, x ? c.x_notch2_width : c.y_notch2_width,
                      x ? c.x_notch2_depth : c.y_notch2_depth};
      return PidParameters::make(g, ts_);
    };
    try {
      const PidParameterSet next{axis(0), axis(1)};
      gains_ = next;
      law_->setGains(next);
      NODELET_INFO("controller: new gains x kp %.4g ki %.4g kd %.3g, y kp %.4g ki %.4g kd %.3g", next[0].gains.kp,
                   next[0].gains.ki, next[0].gains.kd, next[1].gains.kp, next[1].gains.ki, next[1].gains.kd);
    } catch (const std::invalid_argument& e) {
      NODELET_ERROR("controller: gains refused, keeping the previous ones: %s", e.what());
    }
  }

  static TrajectoryRequest toRequest(const xystage_msgs::TrajectoryGoal& g) {
    TrajectoryRequest r;
    r.type = g.type;
    r.axes = g.axes;
    r.mode = g.mode;
    r.target = {g.target[0], g.target[1]};
    r.step_height = g.step_height;
    r.step_count = g.step_count;
    r.step_dwell = g.step_dwell;
    r.duration = g.duration;
    r.offset = {g.offset[0], g.offset[1]};
    r.amplitude = g.amplitude;
    r.frequency = g.frequency;
    r.speed = g.speed;
    r.direction = g.direction;
    r.cycles = g.cycles;
    r.settling_cycles = g.settling_cycles;
    r.harmonics = g.harmonics;
    r.approach_time = g.approach_time;
    return r;
  }

  static void fill(const MoveResult& m, std::uint64_t missed, Result* r) {
    r->trajectory_first_index = m.trajectory_first_index;
    r->window_first_index = m.window_first_index;
    r->window_last_index = m.window_last_index;
    r->window_start = m.window_start;
    r->window_end = m.window_end;
    r->sample_count = m.sample_count;
    r->missed_deadlines = missed;
    r->lost_samples = m.lost_samples;
    for (int a = 0; a < 2; ++a) {
      r->max_tracking_error[a] = m.max_tracking_error[a];
      r->rms_tracking_error[a] = m.rms_tracking_error[a];
      r->rise_time[a] = m.step[a].rise_time;
      r->overshoot[a] = m.step[a].overshoot;
      r->settling_time[a] = m.step[a].settling_time;
      r->steady_state_error[a] = m.step[a].steady_state_error;
      r->time_constant[a] = m.step[a].time_constant;
    }
    r->max_contour_error = m.max_contour_error;
    r->rms_contour_error = m.rms_contour_error;
  }

  void abort(GoalHandle& handle, std::uint8_t code, const std::string& why) {
    Result r;
    r.error_code = code;
    r.error_string = why;
    NODELET_WARN("controller: goal not executed: %s", why.c_str());
    handle.setAborted(r, why);
  }

  void execute(GoalHandle& handle) {
    const xystage_msgs::TrajectoryGoalConstPtr goal = handle.getGoal();
    if (!attached_ || !law_->running()) {
      abort(handle, Result::NOT_READY, "the controller is not attached to a running sample loop (loop '" + loop_name_ +
                                   "'), or the loop is in its safe state");
      return;
    }
    xystage_driver::Sample now;
    const xystage_driver::LoopStatistics before = host_->statistics();
    if (!monitor_.waitForIndex(before.samples > 0 ? before.samples - 1 : 0, std::chrono::milliseconds(2000)) ||
        !monitor_.latest(&now)) {
      abort(handle, Result::NOT_READY, "no sample from the loop '" + loop_name_ + "' within 2 s");
      return;
    }
    if (now.flags & xystage_driver::fault::kSafeState) {
      abort(handle, Result::NOT_READY, "the loop is in its safe state (fault flags 0x" + std::to_string(now.flags) +
                                   "); call /xystage/driver/reset_fault first");
      return;
    }
    std::string why;
    std::shared_ptr<PreparedTrajectory> move = builder_->build(toRequest(*goal), now.position, &why);
    if (!move) {
      abort(handle, Result::INVALID_GOAL, why);
      return;
    }
    NODELET_INFO("controller: executing %s", move->description.c_str());
    auto record = std::make_shared<MoveRecord>(move, ts_);
    monitor_.arm(record);
    // Named before the law plays the move, so every sample of the move carries the goal's id.
    const std::string goal_id = handle.getGoalID().id;
    host_->setActiveGoal(goal_id);
    law_->play(move);
    const auto feedback_period = std::chrono::milliseconds(static_cast<int>(feedback_period_ * 1000));
    std::uint64_t last_seen = 0;
    auto last_progress = std::chrono::steady_clock::now();
    bool preempted = false;
    std::string following;     // why the move was stopped for a following error, empty otherwise
    int over_limit_checks = 0;  // consecutive feedback periods with an error beyond max_following_error
    while (!monitor_.waitDone(*record, feedback_period)) {
      if (server_->preemptRequested() || !ros::ok()) {
        preempted = true;
        law_->hold(move->mode[0]);  // controlled hold where the reference is; the move's samples stay recorded
        monitor_.waitDone(*record, std::chrono::milliseconds(2000));
        break;
      }
      const MoveProgress p = monitor_.progress(*record);
      xystage_msgs::TrajectoryFeedback f;
      f.progress = p.progress;
      f.elapsed = p.elapsed;
      f.sample_index = p.sample_index;
      for (int a = 0; a < 2; ++a) {
        f.error[a] = p.error[a];
        f.max_tracking_error[a] = p.max_tracking_error[a];
        f.rms_tracking_error[a] = p.rms_tracking_error[a];
      }
      handle.publishFeedback(f);
      // Following error: the stage no longer follows the command (amplifier saturated or failed, actuator
      // blocked). Two feedback periods in a row, so that the transient of a step never counts.
      int worst = -1;
      for (int a = 0; a < 2; ++a) {
        if (max_following_error_ > 0.0 && move->moving[a] && std::abs(p.error[a]) > max_following_error_ &&
            (worst < 0 || std::abs(p.error[a]) > std::abs(p.error[worst]))) {
          worst = a;
        }
      }
      over_limit_checks = worst >= 0 ? over_limit_checks + 1 : 0;
      if (over_limit_checks >= 2) {
        char text[256];
        std::snprintf(text, sizeof(text),
                      "following error on %s: %.3g um, beyond max_following_error %.3g um for %.2f s of wall time "
                      "(amplifier saturated or failed, or the actuator blocked?); holding the reference",
                      kAxisNames[worst], p.error[worst] * 1e6, max_following_error_ * 1e6, 2 * feedback_period_);
        following = text;
        law_->hold(move->mode[0]);
        monitor_.abandon(*record, MoveOutcome::kFaulted);
        break;
      }
      const auto now_wall = std::chrono::steady_clock::now();
      if (p.sample_index != last_seen) {
        last_seen = p.sample_index;
        last_progress = now_wall;
      } else if (now_wall - last_progress > std::chrono::seconds(5)) {
        monitor_.abandon(*record, MoveOutcome::kFaulted);  // the loop stopped delivering samples
        break;
      }
    }
    monitor_.disarm();
    host_->setActiveGoal("");  // before the result goes out: the client may look at the state next
    const MoveResult m = monitor_.result(*record);
    Result r;
    fill(m, host_->statistics().missed_deadlines - before.missed_deadlines, &r);
    if (preempted || m.outcome == MoveOutcome::kInterrupted) {
      r.error_code = Result::PREEMPTED;
      r.error_string = "preempted: holding at the reference of the last sample played";
      handle.setCanceled(r, r.error_string);  // ACTIVE/PREEMPTING -> PREEMPTED
    } else if (m.outcome == MoveOutcome::kFaulted) {
      r.error_code = Result::FAULT;
      const std::uint32_t flags = host_->statistics().fault_flags;
      if (!following.empty()) {
        r.error_string = following;
      } else if (flags & xystage_driver::fault::kSafeState) {
        r.error_string = "the loop entered its safe state during the move (" + xystage_driver::describeFaultFlags(flags) +
                         "); call " + loop_name_ + "/reset_fault once the cause is gone";
      } else {
        r.error_string = "the loop stopped delivering samples during the move";
      }
      handle.setAborted(r, r.error_string);
    } else {
      r.error_code = Result::SUCCESS;
      handle.setSucceeded(r);
    }
  }

  double ts_ = 5e-5;
  double feedback_period_ = 0.1;
  double max_following_error_ = 5.0e-6;
  double loop_timeout_ = 10.0;
  double waited_ = 0.0;
  std::string loop_name_;
  PidParameterSet gains_;
  std::unique_ptr<TrajectoryBuilder> builder_;
  std::unique_ptr<TrajectoryControlLaw> law_;
  MoveMonitor monitor_;
  xystage_driver::LoopHost* host_ = nullptr;
  std::atomic<bool> attached_{false};
  std::unique_ptr<TrajectoryServer> server_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<GainsConfig>> reconfigure_;
  ros::WallTimer attach_timer_;
};

}  // namespace xystage_control

PLUGINLIB_EXPORT_CLASS(xystage_control::ControllerNodelet, nodelet::Nodelet)
