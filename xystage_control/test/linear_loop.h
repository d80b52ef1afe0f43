// Test harness for tier-1 tests: the control law closed around two linear plants (no driver), producing the
// same Sample stream the driver's loop would, so that MoveMonitor metrics can be checked without a simulator.
#pragma once

#include <algorithm>
#include <vector>

#include "xystage_control/law/trajectory_control_law.h"
#include "xystage_control/supervision/move_monitor.h"
#include "xystage_driver/linear_plant.h"

namespace xystage_control::testing {

class LinearLoop {
 public:
  LinearLoop(xystage_driver::DiscreteStateSpace x, xystage_driver::DiscreteStateSpace y, double ts)
      : plant_{std::move(x), std::move(y)}, ts_(ts) {}

  void setSteadyState(const AxisArray& command) {
    for (int a = 0; a < 2; ++a) {
      plant_[a].setSteadyState(command[a]);
      command_[a] = command[a];
    }
  }
  /// Static cross-coupling: the Y reading gets `x_to_y` times the X plant's output added (Table V: ~1.5 %).
  void setCoupling(double x_to_y) { x_to_y_ = x_to_y; }
  void attach(TrajectoryControlLaw* law) {
    law_ = law;
    law_->starting(measure(), command_);
  }
  /// From now on, before every `every`-th sample the loop skips `count` slots, as the real-time loop does on the
  /// wall-clock grid after a late cycle: the plants keep running with the held command, the index jumps.
  void skipSlots(std::size_t every, std::uint32_t count) {
    skip_every_ = every;
    skip_count_ = count;
  }
  /// Run n samples; every sample goes to `monitor` (when set) in blocks, like the driver's drain thread (a block
  /// ends before a skip, as there).
  void run(std::size_t n, xystage_driver::SampleObserver* monitor = nullptr) {
    std::vector<xystage_driver::Sample> block;
    block.reserve(200);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t skipped = 0;
      if (skip_every_ > 0 && ++since_skip_ == skip_every_) {
        since_skip_ = 0;
        skipped = skip_count_;
        for (std::uint32_t k = 0; k < skipped; ++k) {
          for (int a = 0; a < 2; ++a) plant_[a].step(command_[a]);
        }
        index_ += skipped;
        if (monitor != nullptr && !block.empty()) {
          monitor->onSamples(block.data(), block.size(), 0);
          block.clear();
        }
      }
      xystage_driver::Measurement m = measure();
      m.skipped = skipped;
      xystage_driver::ControlOutput out;
      law_->update(m, ts_ * (1 + skipped), out);
      xystage_driver::Sample s;
      s.index = m.index;
      s.time = m.time;
      s.skipped_before = skipped;
      s.position = m.position;
      s.reference = out.reference;
      s.feedforward = out.feedforward;
      s.mode = out.mode;
      s.flags = (skipped > 0 ? xystage_driver::fault::kSamplesSkipped : 0u) | out.flags;
      for (int a = 0; a < 2; ++a) {
        command_[a] = std::clamp(out.command[a], 0.0, 10.0);
        s.command[a] = command_[a];
        plant_[a].step(command_[a]);
      }
      ++index_;
      block.push_back(s);
      if (monitor != nullptr && (block.size() == 200 || i + 1 == n)) {
        monitor->onSamples(block.data(), block.size(), 0);
        block.clear();
      }
    }
  }
  xystage_driver::Measurement measure() const {
    xystage_driver::Measurement m;
    m.index = index_;
    m.time = index_ * ts_;
    for (int a = 0; a < 2; ++a) m.position[a] = plant_[a].output(0.0);  // strictly proper: no feedthrough
    m.position[1] += x_to_y_ * m.position[0];
    return m;
  }
  const AxisArray& command() const { return command_; }
  std::uint64_t index() const { return index_; }

 private:
  std::array<xystage_driver::DiscreteStateSpace, 2> plant_;
  double ts_;
  TrajectoryControlLaw* law_ = nullptr;
  AxisArray command_{};
  std::uint64_t index_ = 0;
  std::size_t skip_every_ = 0, since_skip_ = 0;
  std::uint32_t skip_count_ = 0;
  double x_to_y_ = 0.0;
};

}  // namespace xystage_control::testing
