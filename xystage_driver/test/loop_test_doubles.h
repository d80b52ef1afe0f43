// Test doubles shared by the loop tests: a scripted device, a recording PI law, a collecting observer, a
// seeded simulator.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "xystage_driver/control_law.h"
#include "xystage_driver/device.h"
#include "xystage_driver/simulated_stage.h"

namespace loop_test {
using namespace xystage_driver;
constexpr double kTs = 5e-5;

/// A device whose readings the test scripts and whose writes it records.
class ScriptedDevice : public Device {
 public:
  bool open(std::string*) override { return open_ = true; }
  void close() noexcept override { open_ = false; }
  bool isOpen() const noexcept override { return open_; }
  std::string description() const override { return "scripted"; }
  const DeviceLimits& limits() const noexcept override { return limits_; }
  const AxisCalibration& calibration(int) const noexcept override { return calibration_; }
  bool read(DeviceReading& reading) noexcept override {
    reading.position = position;
    reading.status = 0;
    ++reads;
    return true;
  }
  bool write(const AxisArray& voltage) noexcept override {
    written.push_back(voltage);
    // A stage that follows the voltage with 3.7 um/V unless told to freeze.
    if (!frozen) position = {3.7e-6 * voltage[0], 3.7e-6 * voltage[1]};
    return true;
  }
  AxisArray position{0.0, 0.0};
  bool frozen = false;
  std::vector<AxisArray> written;
  int reads = 0;

 private:
  bool open_ = false;
  DeviceLimits limits_;
  AxisCalibration calibration_;
};

/// Proportional-integral law towards a fixed reference, recording its call sequence.
class RecordingLaw : public ControlLaw {
 public:
  void starting(const Measurement& m, const AxisArray& last_command) noexcept override {
    ++starts;
    start_index = m.index;
    start_command = last_command;
    integral = last_command;
  }
  void update(const Measurement& m, double period, ControlOutput& out) noexcept override {
    ++updates;
    for (int a = 0; a < kAxisCount; ++a) {
      const double e = reference[a] - m.position[a];
      integral[a] += 2000.0 * period * e / 3.7e-6;
      out.reference[a] = reference[a];
      out.command[a] = output_nan ? NAN : integral[a];
      out.mode[a] = ControllerMode::kFeedback;
    }
  }
  void stopping(const Measurement& m) noexcept override {
    ++stops;
    stop_index = m.index;
  }
  AxisArray reference{10e-6, 20e-6};
  AxisArray integral{};
  bool output_nan = false;
  int starts = 0, updates = 0, stops = 0;
  std::uint64_t start_index = 0, stop_index = 0;
  AxisArray start_command{};
};

/// Collects every sample; checks contiguity including reported losses and skips (an unexplained jump is a gap).
class CollectingObserver : public SampleObserver {
 public:
  void onSamples(const Sample* samples, std::size_t count, std::uint64_t lost_before) override {
    if (sleep_first_call_s > 0.0 && calls == 0)
      std::this_thread::sleep_for(std::chrono::duration<double>(sleep_first_call_s));
    ++calls;
    lost += lost_before;
    for (std::size_t i = 0; i < count; ++i) {
      skipped += samples[i].skipped_before;
      const std::uint64_t expected = next_index + (i == 0 ? lost_before : 0) + samples[i].skipped_before;
      if (samples[i].index != expected) ++gaps;
      next_index = samples[i].index + 1;
      received.push_back(samples[i]);
    }
  }
  std::vector<Sample> received;
  std::uint64_t next_index = 0, lost = 0, gaps = 0, skipped = 0;
  int calls = 0;
  double sleep_first_call_s = 0.0;
};
/// The simulator (every effect on) with `seed`, opened: the stage of the seeded repeatability tests.
inline std::unique_ptr<SimulatedStage> seededStage(std::uint64_t seed) {
  SimulatorConfig sim;
  sim.seed = seed;
  auto stage = std::make_unique<SimulatedStage>(sim);
  stage->open(nullptr);
  return stage;
}

}  // namespace loop_test
