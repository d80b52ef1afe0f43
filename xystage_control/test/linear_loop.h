// Test harness for tier-1 tests: the control law closed around two linear plants (no driver), producing the
// same Sample stream the driver's loop would, so that MoveMonitor metrics can be checked without a simulator.
#pragma once

#include <algorithm>
#include <vector>

#include "xystage_control/move_monitor.h"
#include "xystage_control/trajectory_control_law.h"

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
  /// Run n samples; every sample goes to `monitor` (when set) in blocks, like the driver's drain thread.
  void run(std::size_t n, xystage_driver::SampleObserver* monitor = nullptr) {
    std::vector<xystage_driver::Sample> block;
    block.reserve(200);
    for (std::size_t i = 0; i < n; ++i) {
      const xystage_driver::Measurement m = measure();
      xystage_driver::ControlOutput out;
      law_->update(m, ts_, out);
      xystage_driver::Sample s;
      s.index = m.index;
      s.time = m.time;
      s.position = m.position;
      s.reference = out.reference;
      s.feedforward = out.feedforward;
      s.mode = out.mode;
      s.flags = out.flags;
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
  double x_to_y_ = 0.0;
};

}  // namespace xystage_control::testing
