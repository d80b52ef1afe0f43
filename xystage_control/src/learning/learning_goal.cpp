// LearningGoal (learning_goal.h): the checks of a learning request, the corrections, the pass loop, the saving.
#include "xystage_control/learning/learning_goal.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "xystage_params/config_error.h"

namespace xystage_control {

namespace {

const char* const kAxisNames[2] = {"x", "y"};

double norm(const AxisArray& v) {
  return std::hypot(v[0], v[1]);
}

}  // namespace

std::int64_t nextPassStart(const PreparedTrajectory& played, double pass_pause, double sample_period) {
  const std::int64_t last = played.start_index.load(std::memory_order_acquire) +
                            static_cast<std::int64_t>(played.totalSamples()) - 1;
  return last + 1 + static_cast<std::int64_t>(std::llround(pass_pause / sample_period));
}

std::unique_ptr<LearningGoal> LearningGoal::start(const LearningRequest& request, const PreparedTrajectory& move,
                                                  const LearningSetup& setup, std::string* why) {
  if (request.mode < LearningRequest::kFromZero || request.mode > LearningRequest::kPlaySaved) {
    *why = "learning_mode " + std::to_string(request.mode) +
           " is not LEARN_FROM_ZERO (0), LEARN_CONTINUE (1) or LEARN_PLAY_SAVED (2)";
    return nullptr;
  }
  if (request.mode != LearningRequest::kPlaySaved && request.passes <= 0) {
    *why = "learning_passes must be > 0 to learn (learning_mode, save_learned or learning_gain are set)";
    return nullptr;
  }
  if (request.mode != LearningRequest::kPlaySaved && request.passes > setup.options.max_passes) {
    // Refused, not capped: a lab that asks for N passes should not find fewer in the result without asking why.
    *why = "learning_passes " + std::to_string(request.passes) + " exceeds learning/max_passes " +
           std::to_string(setup.options.max_passes) + " (the controller's config, controller.yaml)";
    return nullptr;
  }
  if (move.kind != PreparedTrajectory::Kind::kPlay || move.shape == Shape::kIdentify) {
    *why = "learning: an IDENTIFY goal is a measurement, it is not learned";
    return nullptr;
  }
  for (int a = 0; a < 2; ++a) {
    if (move.moving[a] && move.mode[a] == ControllerMode::kFeedback) {
      *why =
          "learning: mode FEEDBACK plays no feedforward, where the correction is added; use FEEDFORWARD_FEEDBACK "
          "or FEEDFORWARD";
      return nullptr;
    }
  }
  std::unique_ptr<LearningGoal> g(new LearningGoal(request, setup, learning::learningKey(move)));
  g->description_ = move.description;
  g->samples_ = move.properSamples();
  if (request.learning_gain != 0.0) g->setup_.options.learning_gain = request.learning_gain;
  g->setup_.options.rest_extension = learning::restExtension(move);
  try {
    g->setup_.options.validate();
  } catch (const xystage_params::ConfigError& e) {
    char gain[32];
    std::snprintf(gain, sizeof gain, "%g", request.learning_gain);
    *why = std::string("learning_gain ") + gain + " refused (" + e.what() + ")";
    if (request.learning_gain == 0.0) *why = std::string("config learning/ refused: ") + e.what();
    return nullptr;
  }
  std::optional<learning::LearnedCorrection> saved;
  if (request.mode != LearningRequest::kFromZero) {
    std::string not_loaded;
    saved = g->store_.load(g->key_, setup.sample_period, g->samples_, &not_loaded);
    if (!saved) {
      *why =
          "no usable learned correction for this goal (key " + g->key_ + ") in " + setup.directory + ": " + not_loaded;
      return nullptr;
    }
    g->file_ = setup.directory + "/" + g->key_ + ".yaml";
  }
  if (request.mode == LearningRequest::kPlaySaved) {
    g->saved_ = saved->correction;
    return g;
  }
  std::array<std::optional<learning::AxisLearningFilter>, 2> filters;
  for (int a = 0; a < 2; ++a) {
    if (!move.moving[a]) continue;
    const PidParameters* feedback = move.mode[a] == ControllerMode::kFeedforward ? nullptr : &setup.gains[a];
    try {
      filters[a].emplace(setup.plants[a], feedback, setup.sample_period, g->setup_.options);
    } catch (const learning::LearningRefused& e) {
      *why = std::string("learning filter refused on ") + kAxisNames[a] + ": " + e.what();
      return nullptr;
    } catch (const std::invalid_argument& e) {
      *why = std::string("learning filter of ") + kAxisNames[a] + ": " + e.what();
      return nullptr;
    }
  }
  try {
    g->run_ = std::make_unique<learning::LearningRun>(std::move(filters), g->samples_, g->setup_.options,
                                                      saved ? &saved->correction : nullptr);
  } catch (const std::invalid_argument& e) {
    *why = std::string("learning: ") + e.what();
    return nullptr;
  }
  return g;
}

bool LearningGoal::prepare(PreparedTrajectory& move, std::string* why) {
  try {
    if (run_) clipped_ += run_->limitToRange(move, setup_.output_min, setup_.output_max);
    learning::addCorrection(move, run_ ? run_->nextCorrection() : saved_, setup_.output_min, setup_.output_max);
  } catch (const std::invalid_argument& e) {
    *why = "pass " + std::to_string(passNumber()) + "'s correction: " + e.what();
    return false;
  }
  return true;
}

void LearningGoal::finishPass(const MoveRecord& record, const MoveResult& m) {
  PassSummary p;
  p.rms_error = m.rms_tracking_error;
  p.max_error = m.max_tracking_error;
  p.learning_gain = run_ ? setup_.options.learning_gain : 0.0;
  const int number = passNumber();
  const std::size_t missing = record.missingSamples();
  if (run_ && missing > 0) {
    notes_ += "; pass " + std::to_string(number) + " had " + std::to_string(missing) +
              " missing samples (realtime pacing dropped them): not learned from";
  } else if (run_) {
    const PreparedTrajectory& t = record.move();
    run_->addPass(record.properError(), t.settling_samples, t.properSamples() - t.trailing_samples);
    learned_pass_.push_back(number);
    const learning::PassRecord& h = run_->history().back();
    p.learned = true;
    p.rolled_back = h.rolled_back;
    p.learning_gain = h.learning_gain;
  }
  passes_.push_back(p);
}

GoalVerdict LearningGoal::playPasses(std::shared_ptr<PreparedTrajectory> move, const PassPlayer& player) {
  GoalVerdict verdict;
  const auto reserve = [&](std::int64_t index) {
    if (player.reserve) player.reserve(index);
  };
  for (;;) {
    const int pass = passNumber();
    const PlayedPass played = player.play(move, pass, passes_.empty() ? nullptr : &passes_.back());
    verdict = played.verdict;
    if (verdict.code != GoalCode::kSuccess) break;
    finishPass(*played.record, played.result);
    PassSummary& done = passes_.back();
    if (move->start_at >= 0) done.start_delay = move->start_index.load(std::memory_order_acquire) - move->start_at;
    if (done.start_delay > 0) {
      char line[160];
      std::snprintf(line, sizeof line,
                    "pass %d started %lld samples (%.3f s) late: its update took longer than learning/pass_pause", pass,
                    static_cast<long long>(done.start_delay), done.start_delay * setup_.sample_period);
      note(line);
    }
    player.finished(pass, done, *played.record);
    if (finished()) break;
    if (player.preempt_requested()) {
      verdict = {GoalVerdict::End::kCanceled, GoalCode::kPreempted,
                 "preempted (cancelled or replaced by a newer goal) after learning pass " + std::to_string(pass)};
      break;
    }
    // The next pass starts at an index this goal fixes, whatever the update below takes (lockstep waits for it).
    const std::int64_t next_start = nextPassStart(*move, setup_.options.pass_pause, setup_.sample_period);
    reserve(next_start);
    std::string why;
    move = player.rebuild(&why);
    if (!move || !prepare(*move, &why)) {  // the passes played stand: the goal still succeeds
      reserve(-1);
      note("stopped before pass " + std::to_string(pass + 1) + ": " + why);
      break;
    }
    move->start_at = next_start;
    if (player.preempt_requested()) {  // a cancel during the update: its hold ended the reservation
      reserve(-1);
      verdict = {GoalVerdict::End::kCanceled, GoalCode::kPreempted,
                 "preempted (cancelled or replaced by a newer goal) after learning pass " + std::to_string(pass)};
      break;
    }
  }
  saveIfAsked();
  return verdict;
}

bool LearningGoal::finished() const {
  if (!run_) return !passes_.empty();
  return run_->finished() || static_cast<std::int64_t>(passes_.size()) >= request_.passes;
}

int LearningGoal::bestPass() const {
  if (!run_ || run_->history().empty()) return passes_.empty() ? 0 : 1;
  const auto& h = run_->history();
  std::size_t best = 0;
  for (std::size_t i = 1; i < h.size(); ++i) {
    if (norm(h[i].rms_error) < norm(h[best].rms_error)) best = i;
  }
  return learned_pass_[best];
}

std::string LearningGoal::status() const {
  std::string s;
  if (!run_) {
    s = "played the saved correction once (no learning)";
  } else if (run_->history().empty()) {
    s = "no pass learned from";
  } else {
    s = run_->status();
    if (!run_->finished() && static_cast<std::int64_t>(passes_.size()) >= request_.passes) {
      // The run would go on: say why it stopped; the core's "pass N played" adds nothing to that.
      const std::string plain = "pass " + std::to_string(run_->history().size()) + " played";
      s = "learning_passes (" + std::to_string(request_.passes) + ") played, the error still falling" +
          (s == plain ? std::string() : "; " + s);
    }
  }
  if (clipped_ > 0) s += "; " + std::to_string(clipped_) + " correction samples clipped to the amplifier's range";
  return s + notes_;
}

void LearningGoal::saveIfAsked() {
  if (!request_.save || !run_) return;
  if (run_->history().empty()) {
    notes_ += "; not saved: no pass was learned from";
    return;
  }
  learning::LearnedCorrection c;
  c.key = key_;
  c.sample_period = setup_.sample_period;
  c.correction = run_->bestCorrection();
  c.history = run_->history();
  c.description = description_;
  std::string why;
  if (store_.save(c, &why)) {
    file_ = setup_.directory + "/" + key_ + ".yaml";
    notes_ += "; saved pass " + std::to_string(bestPass()) + "'s correction";
  } else {
    notes_ += "; not saved: " + why;
  }
}

}  // namespace xystage_control
