#include "xystage_driver/loop_host.h"

namespace xystage_driver {

LoopRegistry& LoopRegistry::instance() {
  static LoopRegistry registry;
  return registry;
}

void LoopRegistry::add(const std::string& name, const std::shared_ptr<LoopHost>& host) {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_[name] = Entry{host, {}};
}

void LoopRegistry::remove(const std::string& name, const LoopHost* host) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = entries_.find(name);
  if (it == entries_.end()) return;
  const std::shared_ptr<LoopHost> registered = it->second.host.lock();
  if (registered == nullptr || registered.get() == host) entries_.erase(it);
}

std::weak_ptr<LoopHost> LoopRegistry::find(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = entries_.find(name);
  return it == entries_.end() ? std::weak_ptr<LoopHost>() : it->second.host;
}

bool LoopRegistry::lendActiveGoalSource(const std::string& name, const std::weak_ptr<const ActiveGoalSource>& source) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = entries_.find(name);
  if (it == entries_.end() || it->second.host.expired()) return false;
  it->second.goals = source;
  return true;
}

std::string LoopRegistry::activeGoal(const std::string& name, std::uint64_t index) const {
  std::shared_ptr<const ActiveGoalSource> source;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(name);
    if (it != entries_.end()) source = it->second.goals.lock();
  }
  // Asked outside the registry's mutex: the source has a lock of its own.
  return source ? source->activeGoal(index) : std::string();
}

}  // namespace xystage_driver
