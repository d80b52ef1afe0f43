#include "xystage_control/supervision/loop_link.h"

#include <cmath>
#include <cstdio>
#include <utility>

namespace xystage_control {

LoopLink::LoopLink(std::string loop_name, xystage_driver::LoopRegistry& registry)
    : name_(std::move(loop_name)), registry_(registry) {}

std::shared_ptr<xystage_driver::LoopHost> LoopLink::lock() const {
  std::lock_guard<std::mutex> guard(mutex_);
  return host_.lock();
}

LoopLink::Attach LoopLink::attach(xystage_driver::ControlLaw* law, xystage_driver::SampleObserver* observer,
                                  double expected_period, std::string* why) {
  std::lock_guard<std::mutex> guard(mutex_);
  auto say = [why](std::string text) {
    if (why != nullptr) *why = std::move(text);
  };
  if (attached_.load(std::memory_order_acquire)) {
    say("already attached to the loop '" + name_ + "'");
    return Attach::kRefused;
  }
  const std::shared_ptr<xystage_driver::LoopHost> host = registry_.find(name_).lock();
  if (host == nullptr) {
    say("no sample loop '" + name_ + "' registered in this process");
    return Attach::kNoLoop;
  }
  if (std::abs(host->samplePeriod() - expected_period) > 1e-12) {
    char text[160];
    std::snprintf(text, sizeof(text), "the loop runs at %.3g s but the nominal plant was identified for %.3g s",
                  host->samplePeriod(), expected_period);
    say(text);
    return Attach::kWrongPeriod;
  }
  host->addSampleObserver(observer);
  std::string refused;
  if (!host->attachController(law, &refused)) {
    host->removeSampleObserver(observer);
    say("cannot attach to '" + name_ + "': " + refused);
    return Attach::kRefused;
  }
  registry_.lendActiveGoalSource(name_, goals_);
  host_ = host;
  law_ = law;
  observer_ = observer;
  attached_.store(true, std::memory_order_release);
  return Attach::kAttached;
}

void LoopLink::detach() {
  std::lock_guard<std::mutex> guard(mutex_);
  if (!attached_.exchange(false, std::memory_order_acq_rel)) return;
  if (const std::shared_ptr<xystage_driver::LoopHost> host = host_.lock()) {
    host->detachController(law_);
    host->removeSampleObserver(observer_);
  }
  host_.reset();
  law_ = nullptr;
  observer_ = nullptr;
}

bool LoopLink::alive() const {
  return attached() && lock() != nullptr;
}

bool LoopLink::statistics(xystage_driver::LoopStatistics* out) const {
  const std::shared_ptr<xystage_driver::LoopHost> host = lock();
  if (host == nullptr) return false;
  *out = host->statistics();
  return true;
}

bool LoopLink::setActiveGoal(const std::string& goal_id) {
  const std::shared_ptr<xystage_driver::LoopHost> host = lock();
  if (host == nullptr) {
    goals_->set(0, "");  // nobody publishes samples any more; forget the goal
    return false;
  }
  goals_->set(host->statistics().samples, goal_id);
  return true;
}

}  // namespace xystage_control
