#include "xystage_driver/loop_host.h"

namespace xystage_driver {

LoopRegistry& LoopRegistry::instance() {
  static LoopRegistry registry;
  return registry;
}

void LoopRegistry::add(const std::string& name, LoopHost* host) {
  std::lock_guard<std::mutex> lock(mutex_);
  hosts_[name] = host;
}

void LoopRegistry::remove(const std::string& name, LoopHost* host) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = hosts_.find(name);
  if (it != hosts_.end() && it->second == host) hosts_.erase(it);
}

LoopHost* LoopRegistry::find(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = hosts_.find(name);
  return it == hosts_.end() ? nullptr : it->second;
}

}  // namespace xystage_driver
