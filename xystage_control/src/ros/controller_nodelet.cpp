// xystage_control/ControllerNodelet: the thin ROS wrapper of the controller. Loaded into the driver's nodelet
// manager, it attaches a TrajectoryControlLaw to the driver's 20 kHz loop (LoopLink: a weak handle found in
// xystage_driver::LoopRegistry), serves the Trajectory action (/xystage/trajectory) and takes gains from
// dynamic_reconfigure. Parameters: controller_config.cpp; messages: trajectory_messages.cpp; what to do while a
// goal runs and how it ends: GoalSupervisor. This file only wires them together.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>

#include <dynamic_reconfigure/server.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include "controller_config.h"
#include "xystage_control/learning/learning_goal.h"
#include "single_goal_server.h"
#include "trajectory_messages.h"
#include "xystage_control/control/gain_acceptance.h"
#include "xystage_control/control/gain_table.h"
#include "xystage_control/supervision/goal_supervisor.h"
#include "xystage_control/control/loop_design.h"
#include "xystage_control/supervision/loop_link.h"
#include "xystage_control/supervision/move_monitor.h"
#include "xystage_control/law/trajectory_control_law.h"

namespace xystage_control {
namespace {

using TrajectoryServer = SingleGoalServer<xystage_msgs::TrajectoryAction>;
using GoalHandle = TrajectoryServer::GoalHandle;
using Result = xystage_msgs::TrajectoryResult;

double wallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

class ControllerNodelet : public nodelet::Nodelet {
 public:
  ~ControllerNodelet() override { shutdown(); }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();          // /xystage
    ros::NodeHandle& pnh = getPrivateNodeHandle();  // /xystage/controller
    try {
      config_ = loadControllerConfig(nh, getName());  // throws xystage_params::ParamError naming key and file
    } catch (const std::exception& e) {
      // Rethrown: nodelet's loader unloads a nodelet whose onInit() throws, `nodelet load` exits non-zero.
      NODELET_FATAL("controller: refusing to start: %s", e.what());
      throw;
    }
    for (const std::string& note : config_.notes) NODELET_INFO("controller %s", note.c_str());
    seedReconfigure(pnh, config_.gains);
    // FEEDBACK start mode: after attaching, and after every fault reset, the stage is held in closed loop where it is.
    const TrajectoryBuilder& b = *config_.builder;
    law_ =
        std::make_unique<TrajectoryControlLaw>(config_.gains, AxisArray{b.inverse(0).dcGain(), b.inverse(1).dcGain()},
                                               xystage_driver::ControllerMode::kFeedback);
    link_ = std::make_unique<LoopLink>(config_.loop_name);
    NODELET_INFO("controller: looking for the sample loop '%s' (param %s)", config_.loop_name.c_str(),
                 pnh.resolveName("loop").c_str());
    server_ = std::make_unique<TrajectoryServer>(
        nh, "trajectory", [this](GoalHandle& goal) { execute(goal); },
        [this] { onPreempt(); });
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<GainsConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback([this](GainsConfig& config, uint32_t level) { reconfigure(config, level); });
    attach_timer_ = nh.createWallTimer(ros::WallDuration(0.1), &ControllerNodelet::tryAttach, this);
  }

  void tryAttach(const ros::WallTimerEvent&) {
    std::string why;
    switch (link_->attach(law_.get(), &monitor_, config_.sample_period, &why)) {
      case LoopLink::Attach::kAttached:
        attach_timer_.stop();
        server_->start();
        NODELET_INFO("controller: attached to '%s', holding position in FEEDBACK; action server %s ready",
                     config_.loop_name.c_str(), getNodeHandle().resolveName("trajectory").c_str());
        return;
      case LoopLink::Attach::kNoLoop:
        waited_ += 0.1;
        if (waited_ >= config_.loop_timeout) {
          NODELET_ERROR_THROTTLE(10.0,
                                 "controller: %s after %.0f s; is the driver nodelet loaded into the same "
                                 "manager? (param %s)",
                                 why.c_str(), waited_, getPrivateNodeHandle().resolveName("loop").c_str());
        }
        return;
      case LoopLink::Attach::kWrongPeriod:
        NODELET_ERROR_THROTTLE(10.0, "controller: %s", why.c_str());
        return;
      case LoopLink::Attach::kRefused:
        NODELET_ERROR_THROTTLE(5.0, "controller: %s", why.c_str());
        return;
    }
  }

  void shutdown() {
    if (server_) server_->shutdown();
    if (link_) link_->detach();  // a no-op when the driver went away first
  }

  // dynamic_reconfigure: a new gain set is checked (every value finite and in its gain-table range, then the
  // margins of each axis's sampled loop on the nominal plant) before it is offered to the loop. A refused set
  // changes nothing, and `c` (the config the server echoes and `dynparam get` shows) is put back to the set in force.
  void reconfigure(GainsConfig& c, uint32_t) {
    if (!law_) return;
    if (!have_accepted_) {  // the first call carries the seeded gains, which are in force already
      accepted_ = c;
      have_accepted_ = true;
    }
    static const char* const kAxes[2] = {"x", "y"};
    const std::string prefix = getPrivateNodeHandle().getNamespace() + "/";
    std::string why;
    PidParameterSet next;
    std::array<LoopMargins, 2> margins{};
    try {
      for (int a = 0; a < 2 && why.empty(); ++a) {
        const PidGains g = gainsFromReconfigure(c, a, config_.gains[a].gains);
        why = checkGainValues(g, kAxes[a], prefix);
        if (!why.empty()) break;
        const GainAcceptance check = acceptGains(g, config_.builder->inverse(a).discretePlant(), config_.sample_period,
                                                 config_.allow_unstable_gains);
        next[a] = check.parameters;
        margins[a] = check.margins;
        if (check.shortfall.empty()) continue;
        if (check.accepted) {
          NODELET_WARN("controller: %s axis gains accepted although %s (%sallow_unstable_gains is true)", kAxes[a],
                       check.shortfall.c_str(), prefix.c_str());
        } else {
          why = std::string(kAxes[a]) + " axis: " + check.shortfall + "; set " + prefix +
                "allow_unstable_gains to true to apply such gains anyway";
        }
      }
    } catch (const std::invalid_argument& e) {
      why = e.what();
    }
    if (!why.empty()) {
      NODELET_ERROR("controller: gains refused, keeping the ones in force: %s", why.c_str());
      c = accepted_;
      return;
    }
    accepted_ = c;
    config_.gains = next;
    law_->setGains(next);
    NODELET_INFO("controller: new gains x: %s (%s); y: %s (%s)", describeGains(next[0].gains).c_str(),
                 describeMargins(margins[0]).c_str(), describeGains(next[1].gains).c_str(),
                 describeMargins(margins[1]).c_str());
  }

  void end(GoalHandle& handle, const GoalVerdict& v, const Result& r = Result()) {
    if (v.code == GoalCode::kNotReady || v.code == GoalCode::kInvalidGoal) {
      NODELET_WARN("controller: goal not executed: %s", v.reason.c_str());
    }
    endGoal(handle, v, r);
  }

  /// The server's preempt hook (ROS callback thread, the moment a cancel or a newer goal arrives): the law holds
  /// from its next sample. What the loop's next sample was then, and the hold, tell the result how long the hold
  /// took to reach the loop (preemptDelay()).
  void onPreempt() {
    xystage_driver::LoopStatistics s;
    const bool alive = link_->statistics(&s);  // before the offer: the hold cannot start before s.samples
    std::shared_ptr<const PreparedTrajectory> hold = law_->hold(hold_mode_.load(std::memory_order_acquire));
    std::lock_guard<std::mutex> lock(preempt_mutex_);
    if (preempt_hold_) return;  // the first hold is the one that stopped the move
    preempt_hold_ = std::move(hold);
    preempt_next_index_ = alive ? static_cast<std::int64_t>(s.samples) : -1;
  }

  /// "; the loop held from sample H, N samples after the server received the request (within T ms of loop time)" when
  /// the preempt hook's hold was taken; "" otherwise.
  std::string preemptDelay() {
    std::lock_guard<std::mutex> lock(preempt_mutex_);
    if (!preempt_hold_ || preempt_next_index_ < 0) return "";
    const std::int64_t held = preempt_hold_->start_index.load(std::memory_order_acquire);
    if (held < preempt_next_index_) return "";
    const std::int64_t n = held - preempt_next_index_;
    char text[200];
    std::snprintf(text, sizeof text,
                  "; the loop held from sample %lld, %lld samples after the server received the request (within "
                  "%.3f ms of loop time)",
                  static_cast<long long>(held), static_cast<long long>(n), (n + 1) * config_.sample_period * 1e3);
    return text;
  }

  void execute(GoalHandle& handle) {
    Readiness ready;
    xystage_driver::LoopStatistics before;
    xystage_driver::Sample now{};
    ready.attached = link_->attached();
    ready.loop_alive = link_->statistics(&before);
    ready.law_running = law_->running();
    if (ready.attached && ready.loop_alive && ready.law_running) {
      ready.have_sample = monitor_.waitForIndex(before.samples > 0 ? before.samples - 1 : 0, std::chrono::seconds(2)) &&
                          monitor_.latest(&now);
      ready.sample_flags = now.flags;
    }
    if (const auto refused = checkReady(ready, config_.loop_name)) return end(handle, *refused);
    std::string why;
    const TrajectoryRequest request = toRequest(*handle.getGoal());
    std::shared_ptr<PreparedTrajectory> move = config_.builder->build(request, now.position, &why);
    if (!move) return end(handle, {GoalVerdict::End::kAborted, GoalCode::kInvalidGoal, why});
    const LearningRequest learn = toLearningRequest(*handle.getGoal());
    std::unique_ptr<LearningGoal> learning;
    if (learn.active()) {
      learning = LearningGoal::start(learn, *move, learningSetup(config_), &why);
      if (!learning || !learning->prepare(*move, &why)) {
        return end(handle, {GoalVerdict::End::kAborted, GoalCode::kInvalidGoal, why});
      }
    }
    if (server_->preemptRequested()) {
      return end(handle, {GoalVerdict::End::kCanceled, GoalCode::kPreempted,
                          "preempted (cancelled or replaced by a newer goal) before it started moving"});
    }
    link_->setActiveGoal(handle.getGoalID().id);  // before the law plays the move: all its samples carry the id
    Result r;
    GoalVerdict verdict;
    if (!learning) {
      verdict = play(handle, move, false, &r, [](const MoveProgress& p) { return toFeedback(p); });
    } else {
      // Learning: the same goal, built again from where the stage is, once per pass with the next correction added.
      PassPlayer player;
      player.play = [&](const std::shared_ptr<PreparedTrajectory>& pass_move, int pass, const PassSummary* last) {
        const bool have_last = last != nullptr;
        const PassSummary previous = have_last ? *last : PassSummary();
        PlayedPass played;
        played.verdict = play(handle, pass_move, true, &r,
                              [pass, have_last, previous](const MoveProgress& p) {
                                return toFeedback(p, pass, have_last ? &previous : nullptr);
                              },
                              &played.record);
        if (played.verdict.code == GoalCode::kSuccess) played.result = monitor_.result(*played.record);
        return played;
      };
      player.finished = [&](int pass, const PassSummary& done, const MoveRecord& record) {
        NODELET_INFO("controller: learning pass %d: RMS error x %.2f nm, y %.2f nm; max x %.2f nm, y %.2f nm%s", pass,
                     done.rms_error[0] * 1e9, done.rms_error[1] * 1e9, done.max_error[0] * 1e9,
                     done.max_error[1] * 1e9, done.rolled_back ? " (rolled back)" : "");
        handle.publishFeedback(toFeedback(monitor_.progress(record), pass, &done));
      };
      player.preempt_requested = [this] { return server_->preemptRequested(); };
      player.rebuild = [&](std::string* why_not) {
        monitor_.latest(&now);
        return config_.builder->build(request, now.position, why_not);
      };
      verdict = learning->playPasses(move, player);
      fillLearningResult(*learning, &r);
      NODELET_INFO("controller: learning %s: %s", learning->key().c_str(), r.learning_status.c_str());
    }
    link_->setActiveGoal("");  // before the result goes out: the client may look at the state next
    end(handle, verdict, r);
  }

  /// Plays `move` to its end as every goal does (MoveMonitor, GoalSupervisor, the preempt hook, feedback through
  /// `feedback`), fills the metrics of `r` and returns how the move ended. `capture`: record its per-sample error
  /// (a learning pass); `played` receives the record.
  template <class Feedback>
  GoalVerdict play(GoalHandle& handle, const std::shared_ptr<PreparedTrajectory>& move, bool capture, Result* r,
                   Feedback feedback, std::shared_ptr<MoveRecord>* played = nullptr) {
    NODELET_INFO("controller: executing %s", move->description.c_str());
    xystage_driver::LoopStatistics before;
    link_->statistics(&before);
    auto record = std::make_shared<MoveRecord>(move, config_.sample_period, capture);
    monitor_.arm(record);
    hold_mode_.store(move->mode[0], std::memory_order_release);
    {
      std::lock_guard<std::mutex> lock(preempt_mutex_);
      preempt_hold_.reset();
    }
    law_->play(move);
    // The server's preempt hook hands the law a hold the moment a cancel or newer goal arrives; one that came
    // between the check above and play() offered its hold before the move, so hold again.
    if (server_->preemptRequested()) law_->hold(move->mode[0]);
    // An open-loop excitation's position does not follow its static reference: no following-error check on it.
    const std::array<bool, 2> supervised = move->follows_reference ? move->moving : std::array<bool, 2>{false, false};
    GoalSupervisor supervisor(config_.supervisor, supervised, wallSeconds());
    const auto period = std::chrono::milliseconds(static_cast<int>(config_.supervisor.feedback_period * 1000));
    while (!monitor_.waitDone(*record, period)) {
      const bool preempt = server_->preemptRequested() || !ros::ok();
      const MoveProgress p = monitor_.progress(*record);
      if (!preempt) handle.publishFeedback(feedback(p));
      const GoalSupervisor::Decision d = supervisor.check(p, wallSeconds(), preempt);
      if (d == GoalSupervisor::Decision::kContinue) continue;
      // Preempt and following error: controlled hold where the reference is; the move's samples stay recorded.
      if (d != GoalSupervisor::Decision::kNoProgress) law_->hold(move->mode[0]);
      if (d == GoalSupervisor::Decision::kPreempt) {
        monitor_.waitDone(*record, std::chrono::seconds(2));
      } else {
        monitor_.abandon(*record, MoveOutcome::kFaulted);
      }
      break;
    }
    monitor_.disarm();
    const MoveResult m = monitor_.result(*record);
    xystage_driver::LoopStatistics after = before;
    const bool alive = link_->statistics(&after);
    fillResult(m, after.missed_deadlines - before.missed_deadlines, r);
    GoalVerdict verdict = supervisor.verdict(m.outcome, after.fault_flags, alive, config_.loop_name);
    if (verdict.code == GoalCode::kPreempted) verdict.reason += preemptDelay();
    if (played) *played = record;
    return verdict;
  }

  ControllerConfig config_;
  double waited_ = 0.0;
  std::unique_ptr<TrajectoryControlLaw> law_;
  std::atomic<ControllerMode> hold_mode_{ControllerMode::kFeedback};  // the executing move's, for the preempt hook
  std::mutex preempt_mutex_;  // preempt hook (callback thread) -> execute (action thread); never taken by the loop
  std::shared_ptr<const PreparedTrajectory> preempt_hold_;
  std::int64_t preempt_next_index_ = -1;  // the loop's next sample when the hook ran
  MoveMonitor monitor_;
  std::unique_ptr<LoopLink> link_;  // after law_ and monitor_: detaches them before they are destroyed
  std::unique_ptr<TrajectoryServer> server_;
  bool have_accepted_ = false;
  GainsConfig accepted_;  // the dynamic_reconfigure config of the gains in force
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<GainsConfig>> reconfigure_;
  ros::WallTimer attach_timer_;
};

}  // namespace xystage_control

PLUGINLIB_EXPORT_CLASS(xystage_control::ControllerNodelet, nodelet::Nodelet)
