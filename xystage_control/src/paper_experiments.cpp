#include "xystage_control/paper_experiments.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace xystage_control {

TrajectoryRequest paperSineRequest(double frequency, ControllerMode mode) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kSine);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(mode);
  r.offset = {20e-6, 20e-6};
  r.amplitude = 2.5e-6;  // 5 um peak-to-peak, Table VI
  r.frequency = frequency;
  return r;
}

StepExperiment paperStepRequests() {
  StepExperiment e;
  e.hold.type = static_cast<int>(Shape::kStep);
  e.hold.axes = kAxisMaskX;
  e.hold.target = {10e-6, 0.0};
  e.hold.duration = 0.3;  // long enough to rest at 10 um: the step's figures assume it starts from rest
  e.step = e.hold;
  e.step.target = {15e-6, 0.0};  // 5 um, Fig. 21
  e.step.duration = 0.2;
  return e;
}

TrajectoryRequest paperStaircaseRequest() {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kStaircase);
  r.axes = kAxisMaskX;
  r.target = {15e-6, 0.0};
  r.step_height = 3e-9;  // Fig. 20: three times the 1 nm RMS sensor noise, resolved only on the level means
  r.step_count = 10;
  r.step_dwell = 0.05;
  return r;
}

TrajectoryRequest paperCircleRequest(double radius, double speed, double frequency) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kCircle);
  r.axes = 3;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  r.offset = {18.6e-6, 18.3e-6};  // 5 V through G(0) on each axis: the most room for the sine voltages
  r.amplitude = radius;
  r.speed = speed;
  r.frequency = frequency;
  return r;
}

TrajectoryRequest paperCrossCouplingRequest() {
  TrajectoryRequest r = paperSineRequest(1.0, ControllerMode::kFeedforwardFeedback);
  r.offset = {18e-6, 18e-6};
  r.amplitude = 13e-6;  // 26 um peak-to-peak, 5 .. 31 um: most of the 41 um travel, so that Y's share is measurable
  return r;
}

AxisArray peakToPeak(const std::vector<xystage_driver::Sample>& samples, std::size_t first) {
  if (first >= samples.size()) throw std::invalid_argument("peakToPeak: no samples after the first one asked for");
  AxisArray lo = samples[first].position, hi = lo;
  for (std::size_t k = first + 1; k < samples.size(); ++k) {
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], samples[k].position[a]);
      hi[a] = std::max(hi[a], samples[k].position[a]);
    }
  }
  return {hi[0] - lo[0], hi[1] - lo[1]};
}

std::vector<LevelStatistics> staircaseLevels(const std::vector<xystage_driver::Sample>& samples, std::size_t first,
                                             std::size_t dwell, std::size_t levels) {
  if (dwell < 2) throw std::invalid_argument("staircaseLevels: dwell must be at least 2 samples");
  if (samples.size() < first + levels * dwell)
    throw std::invalid_argument("staircaseLevels: the samples end before the last level's dwell");
  std::vector<LevelStatistics> out(levels);
  const double n = dwell - dwell / 2;  // samples in the last half
  for (std::size_t level = 0; level < levels; ++level) {
    double sum = 0.0, sq = 0.0;
    for (std::size_t k = first + level * dwell + dwell / 2; k < first + (level + 1) * dwell; ++k) {
      sum += samples[k].position[0];
      sq += samples[k].position[0] * samples[k].position[0];
    }
    out[level].mean = sum / n;
    out[level].std_dev = std::sqrt(std::max(0.0, sq / n - out[level].mean * out[level].mean));
  }
  return out;
}

}  // namespace xystage_control
