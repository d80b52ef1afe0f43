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
#include <optional>
#include <string>
#include <vector>

#include <dynamic_reconfigure/server.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include "controller_config.h"
#include "scan_image_publisher.h"
#include "single_goal_server.h"
#include "startup_home.h"
#include "trajectory_messages.h"
#include "xystage_control/control/gain_table.h"
#include "xystage_control/control/loop_design.h"
#include "xystage_control/law/trajectory_control_law.h"
#include "xystage_control/learning/learning_goal.h"
#include "xystage_control/supervision/goal_player.h"
#include "xystage_control/supervision/goal_supervisor.h"
#include "xystage_control/supervision/loop_link.h"
#include "xystage_control/supervision/move_monitor.h"
#include "xystage_control/supervision/preempt_hold.h"

namespace xystage_control {
namespace {

using TrajectoryServer = SingleGoalServer<xystage_msgs::TrajectoryAction>;
using GoalHandle = TrajectoryServer::GoalHandle;
using Result = xystage_msgs::TrajectoryResult;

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
    preempt_ = std::make_unique<PreemptHold>(law_.get(), link_.get(), config_.sample_period);
    player_ = std::make_unique<GoalPlayer>(law_.get(), &monitor_, link_.get(), preempt_.get(), config_.supervisor,
                                           config_.loop_name, config_.sample_period);
    images_ = std::make_unique<ScanImagePublisher>(pnh);
    frame_id_ = nh.param<std::string>("stage/frame_id", "xystage_base");
    home_ = std::make_unique<StartupHome>(config_, law_.get(), &monitor_, pnh.resolveName("home/position"));
    NODELET_INFO("controller: looking for the sample loop '%s' (param %s)", config_.loop_name.c_str(),
                 pnh.resolveName("loop").c_str());
    server_ = std::make_unique<TrajectoryServer>(
        nh, "trajectory", [this](GoalHandle& goal) { execute(goal); }, [this] { preempt_->onPreempt(); });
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
        home_->start(getNodeHandle());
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
    if (home_) home_->stop();
    if (server_) server_->shutdown();
    if (link_) link_->detach();  // a no-op when the driver went away first
  }

  // dynamic_reconfigure: a new gain set is checked (every value finite and in its gain-table range, then the
  // margins of each axis's sampled loop on the nominal plant) before it is offered to the loop. A refused set
  // changes nothing, and `c` (the config the server echoes and `dynparam get` shows) is put back to the set in force.
  void reconfigure(GainsConfig& c, uint32_t) {
    if (!law_) return;
    if (!accepted_) accepted_ = c;  // the first call carries the seeded gains, which are in force already
    PidParameterSet next;
    std::array<LoopMargins, 2> margins{};
    std::vector<std::string> warnings;
    const std::string why =
        acceptReconfigure(c, config_, getPrivateNodeHandle().getNamespace() + "/", &next, &margins, &warnings);
    for (const std::string& w : warnings) NODELET_WARN("controller: %s", w.c_str());
    if (!why.empty()) {
      NODELET_ERROR("controller: gains refused, keeping the ones in force: %s", why.c_str());
      c = *accepted_;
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

  void execute(GoalHandle& handle) {
    home_->goalArrived();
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
    const std::optional<ImagePlan> image =
        planImage(toImageGoal(*handle.getGoal()), request, *move, driverAuxInputs(config_.loop_name), &why);
    if (!image && !why.empty()) return end(handle, {GoalVerdict::End::kAborted, GoalCode::kInvalidGoal, why});
    const ScanImageLabels labels{handle.getGoalID().id, image ? image->input.name : "",
                                 image ? image->input.unit : "", frame_id_};
    const Imaging imaging{image ? &*image : nullptr, labels};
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
      verdict = play(handle, move, false, imaging, &r, [](const MoveProgress& p) { return toFeedback(p); }).verdict;
    } else {
      // Learning: the same goal, built again from where the stage is, once per pass with the next correction added.
      PassPlayer player;
      std::shared_ptr<const MoveRecord> last_pass;
      player.play = [&](const std::shared_ptr<PreparedTrajectory>& pass_move, int pass, const PassSummary* last) {
        const bool have_last = last != nullptr;
        const PassSummary previous = have_last ? *last : PassSummary();
        const auto feedback = [pass, have_last, previous](const MoveProgress& m) {
          return toFeedback(m, pass, have_last ? &previous : nullptr);
        };
        const GoalPlayer::Played p = play(handle, pass_move, true, imaging, &r, feedback);
        last_pass = p.record;
        return PlayedPass{p.verdict, p.record, p.result};
      };
      player.finished = [&](int pass, const PassSummary& done, const MoveRecord& record) {
        NODELET_INFO("controller: learning pass %d: RMS error x %.2f nm, y %.2f nm; max x %.2f nm, y %.2f nm%s", pass,
                     done.rms_error[0] * 1e9, done.rms_error[1] * 1e9, done.max_error[0] * 1e9, done.max_error[1] * 1e9,
                     done.rolled_back ? " (rolled back)" : "");
        handle.publishFeedback(toFeedback(monitor_.progress(record), pass, &done));
      };
      player.preempt_requested = [this] { return server_->preemptRequested(); };
      // From where the last pass left the stage (its last sample): the same point whenever the update ends.
      player.rebuild = [&](std::string* why_not) {
        return config_.builder->build(request, last_pass->lastPosition(), why_not);
      };
      player.reserve = [this](std::int64_t index) { law_->reserveStart(index); };
      verdict = learning->playPasses(move, player);
      fillLearningResult(*learning, &r);
      NODELET_INFO("controller: learning %s: %s", learning->key().c_str(), r.learning_status.c_str());
    }
    link_->setActiveGoal("");  // before the result goes out: the client may look at the state next
    end(handle, verdict, r);
  }

  /// The image a goal asked for (plan nullptr: none) and its messages' labels.
  struct Imaging {
    const ImagePlan* plan;
    ScanImageLabels labels;
  };

  /// Plays `move` to its end as every goal does (GoalPlayer: monitor, supervisor, the preempt hook), feedback
  /// through `feedback`; fills the metrics of `r`. `capture`: record its per-sample error (a learning pass). With an
  /// image plan, its images are published as they build and returned in `r`.
  template <class Feedback>
  GoalPlayer::Played play(GoalHandle& handle, const std::shared_ptr<PreparedTrajectory>& move, bool capture,
                          const Imaging& imaging, Result* r, Feedback feedback) {
    NODELET_INFO("controller: executing %s", move->description.c_str());
    GoalPlayer::Hooks hooks;
    hooks.preempt_requested = [this] { return server_->preemptRequested(); };
    hooks.shutting_down = [] { return !ros::ok(); };
    hooks.feedback = [&](const MoveProgress& p) { handle.publishFeedback(feedback(p)); };
    if (imaging.plan) {
      hooks.period = [&](MoveRecord& record) {
        monitor_.withImager(record, [&](ScanImager& imager) { images_->publishChanged(imager, imaging.labels, false); });
      };
    }
    GoalPlayer::Played p = player_->play(move, capture, hooks, imaging.plan);
    fillResult(p.result, p.missed_deadlines, r);
    if (ScanImager* imager = p.record->imager()) {  // the monitor is disarmed: nothing feeds it any more
      const bool complete = p.result.outcome == MoveOutcome::kSucceeded;
      images_->publishChanged(*imager, imaging.labels, complete);
      fillImageResult(*imager, imaging.labels, ros::Time::now().toSec(), complete, r);
      NODELET_INFO("controller: image of '%s' %s: %.1f %% of the trace's pixels filled, from %llu samples",
                   imaging.labels.input_name.c_str(), complete ? "complete" : "incomplete (the scan did not end)",
                   r->image_trace_filled * 100.0, static_cast<unsigned long long>(r->image_samples));
    }
    return p;
  }

  ControllerConfig config_;
  double waited_ = 0.0;
  std::unique_ptr<TrajectoryControlLaw> law_;
  MoveMonitor monitor_;
  std::unique_ptr<LoopLink> link_;        // after law_ and monitor_: detaches them before they are destroyed
  std::unique_ptr<PreemptHold> preempt_;  // the server's preempt hook
  std::unique_ptr<GoalPlayer> player_;
  std::unique_ptr<TrajectoryServer> server_;
  std::optional<GainsConfig> accepted_;  // the dynamic_reconfigure config of the gains in force
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<GainsConfig>> reconfigure_;
  ros::WallTimer attach_timer_;
  std::unique_ptr<StartupHome> home_;
  std::unique_ptr<ScanImagePublisher> images_;
  std::string frame_id_;
};

}  // namespace xystage_control

PLUGINLIB_EXPORT_CLASS(xystage_control::ControllerNodelet, nodelet::Nodelet)
