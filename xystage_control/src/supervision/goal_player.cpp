#include "xystage_control/supervision/goal_player.h"

#include <array>
#include <chrono>

namespace xystage_control {
namespace {

double wallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

GoalPlayer::Played GoalPlayer::play(const std::shared_ptr<PreparedTrajectory>& move, bool capture, const Hooks& hooks,
                                    const ImagePlan* image) {
  xystage_driver::LoopStatistics before;
  link_->statistics(&before);
  auto record = std::make_shared<MoveRecord>(move, sample_period_, capture);
  if (image) record->attachImager(std::make_unique<ScanImager>(image->request, image->lines));
  monitor_->arm(record);
  preempt_->arm(move->mode[0]);
  law_->play(move);
  // The server's preempt hook hands the law a hold the moment a cancel or newer goal arrives; one that came
  // between the check before this move and play() offered its hold before the move, so hold again.
  if (hooks.preempt_requested()) preempt_->holdBeforePlay();
  // An open-loop excitation's position does not follow its static reference: no following-error check on it.
  const std::array<bool, 2> supervised = move->follows_reference ? move->moving : std::array<bool, 2>{false, false};
  GoalSupervisor supervisor(settings_, supervised, wallSeconds());
  const auto period = std::chrono::milliseconds(static_cast<int>(settings_.feedback_period * 1000));
  while (!monitor_->waitDone(*record, period)) {
    const bool preempt = hooks.preempt_requested() || hooks.shutting_down();
    const MoveProgress p = monitor_->progress(*record);
    if (!preempt) hooks.feedback(p);
    if (hooks.period) hooks.period(*record);
    const GoalSupervisor::Decision d = supervisor.check(p, wallSeconds(), preempt);
    if (d == GoalSupervisor::Decision::kContinue) continue;
    // Preempt and following error: controlled hold where the reference is; the move's samples stay recorded. A
    // preempt's hold was offered by the server's hook already (PreemptHold offers once: a second offer would replace
    // the first before the loop took it, and lose the receipt-to-hold figure).
    if (d == GoalSupervisor::Decision::kPreempt) {
      preempt_->onPreempt();
    } else if (d == GoalSupervisor::Decision::kFollowingError) {
      law_->hold(move->mode[0]);
    }
    if (d == GoalSupervisor::Decision::kPreempt) {
      monitor_->waitDone(*record, std::chrono::seconds(2));
    } else {
      monitor_->abandon(*record, MoveOutcome::kFaulted);
    }
    break;
  }
  monitor_->disarm();
  Played played;
  played.result = monitor_->result(*record);
  xystage_driver::LoopStatistics after = before;
  const bool alive = link_->statistics(&after);
  played.missed_deadlines = after.missed_deadlines - before.missed_deadlines;
  played.verdict = supervisor.verdict(played.result.outcome, after.fault_flags, alive, loop_name_);
  if (played.verdict.code == GoalCode::kPreempted) played.verdict.reason += preempt_->delay();
  played.record = record;
  return played;
}

}  // namespace xystage_control
