// The fake libcomedi's device (test tree only): what its C functions share between fake_comedi.cpp (open,
// subdevices, calibration) and fake_comedi_io.cpp (the per-cycle I/O: data_read/write, insn lists, digital I/O).
#pragma once

#include <comedilib.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>

#include "fake_comedi_shared.h"
#include "xystage_driver/simulated_stage.h"

namespace fake_comedi {

/// Sets comedi_errno() and errno to `error`; returns -1.
int failWith(int error);
std::int64_t monotonicNs();
/// The environment variable `name`, or `fallback` when unset or empty.
std::string env(const char* name, const std::string& fallback);
/// True when the comma-separated `faults` hold `name` (or `name:<channel>`, the channel into *channel).
bool hasFault(const std::string& faults, const std::string& name, int* channel = nullptr);
/// comedi_errno() of the calling thread.
int lastError();
/// The block of the device opened last (nullptr when none is open), for fake_comedi_counters().
const SharedBlock* lastOpenedBlock();
/// The device opened last (nullptr when it was closed), for fake_comedi_scan().
comedi_t* lastOpenedDevice();
class ScanAcquisition;
/// Stops and frees a device's acquisition (fake_comedi_command.cpp); nothing when none runs.
void endAcquisition(comedi_t* it);
/// The newest scan the reader has taken (read) of the running acquisition, -1 when none.
std::int64_t newestTakenScan(const comedi_t* it);
/// True while an analog-input command runs (instructions on the AI subdevice then fail with EBUSY).
bool acquiring(const comedi_t* it);
/// Busy-waits `ns` (the time a board's ioctl or conversion keeps the caller).
void spin(std::int64_t ns);

/// Wall-time plant behind the converters (the process that reads the AI owns one).
class WallTimePlant {
 public:
  explicit WallTimePlant(std::uint64_t seed) {
    xystage_driver::SimulatorConfig c;  // every effect of config/simulator.yaml's defaults
    c.seed = seed;
    c.quantisation.enabled = false;  // the fake's own 16-bit converters over +-10 V quantise
    period_ns_ = static_cast<std::int64_t>(std::llround(c.sample_period * 1e9));
    stage_ = std::make_unique<xystage_driver::SimulatedStage>(c);
    stage_->open(nullptr);
  }
  /// Advance to `now` with the block's DAC voltages as the amplifier inputs; sensor volts of X and Y.
  void advance(SharedBlock& shm, std::int64_t now) {
    if (start_ns_ == 0) start_ns_ = now;
    const std::uint64_t due = static_cast<std::uint64_t>((now - start_ns_) / period_ns_);
    std::uint64_t pending = due - steps_;
    constexpr std::uint64_t kMaxCatchUp = 2000;  // 0.1 s: after a longer stall, resynchronise
    if (pending > kMaxCatchUp) {
      shm.dropped_steps.fetch_add(pending - kMaxCatchUp, std::memory_order_relaxed);
      steps_ += pending - kMaxCatchUp;
      pending = kMaxCatchUp;
    }
    advanceTo(shm, steps_ + pending);
  }
  /// Advance to plant sample `steps` exactly (the scan clock's: scan k is one step after scan k - 1).
  void advanceTo(SharedBlock& shm, std::uint64_t steps) {
    if (steps <= steps_) return;
    const std::int64_t entered = monotonicNs();
    const xystage_driver::AxisArray u{shm.ao_volts[0].load(std::memory_order_relaxed),
                                      shm.ao_volts[1].load(std::memory_order_relaxed)};
    for (; steps_ < steps; ++steps_) stage_->write(u);
    xystage_driver::DeviceReading reading;
    stage_->read(reading);
    const xystage_driver::AxisArray truth = stage_->truePosition();
    for (int a = 0; a < 2; ++a) {
      const xystage_driver::AxisCalibration& cal = stage_->calibration(a);
      sensor_volts_[a] = (reading.position[a] - cal.sensor_offset) / cal.sensor_gain;
      shm.true_position[a].store(truth[a], std::memory_order_relaxed);
    }
    shm.plant_steps.store(steps_, std::memory_order_relaxed);
    shm.plant_ns.fetch_add(static_cast<std::uint64_t>(monotonicNs() - entered), std::memory_order_relaxed);
  }
  std::uint64_t steps() const { return steps_; }
  double sensorVolts(int axis) const { return sensor_volts_[axis]; }

 private:
  std::unique_ptr<xystage_driver::SimulatedStage> stage_;
  std::int64_t period_ns_ = 50000, start_ns_ = 0;
  std::uint64_t steps_ = 0;
  double sensor_volts_[2] = {1.0, 1.0};  // 0 m reads 1 V
};

}  // namespace fake_comedi

struct comedi_t_struct {
  std::string file;
  std::string calibration_path;
  fake_comedi::SharedBlock* shm = nullptr;
  bool wrong_ranges = false;
  bool no_calibration = false;
  std::uint64_t seed = 1;
  std::unique_ptr<fake_comedi::WallTimePlant> plant;
  std::int64_t call_latency_ns = 0;        ///< FAKE_COMEDI_CALL_LATENCY: each I/O call (one ioctl on a board)
  std::int64_t conversion_latency_ns = 0;  ///< FAKE_COMEDI_CONVERSION_LATENCY: each analog-input conversion
  std::size_t buffer_bytes = 65536;        ///< FAKE_COMEDI_BUFFER_SIZE: the AI command's buffer (comedi's default)
  fake_comedi::ScanAcquisition* acquisition = nullptr;  ///< the running AI command, if any
};
