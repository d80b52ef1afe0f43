// The simulator's detector: it looks at the specimen under the stage's TRUE position (not the measured one) and
// turns the field into a voltage, volts = gain * f + offset, through a first-order low-pass of the given
// bandwidth, plus white Gaussian noise, clamped to its output range. ROS-free.
//
// Time: the field is sampled once per sample period Ts (at the sample's true position) and held over the period
// that ends at that sample; for that piecewise-constant input the low-pass is discretised exactly:
//   y[k] = a y[k-1] + (1 - a) u[k],  a = exp(-2 pi bandwidth Ts),
// so a step of the field reads (1 - a^n) of the step n sample periods after it began (a = 0: no filter).
// The noise comes from the detector's own generator, seeded from the simulator's seed: lockstep runs repeat
// exactly, and switching the detector on does not change the position noise.
#pragma once

#include <cstdint>
#include <memory>
#include <random>

#include "xystage_driver/sample.h"
#include "xystage_driver/specimen.h"

namespace xystage_driver {

struct DetectorConfig {
  bool enabled = false;
  double gain = 1.0;          ///< V per unit of the specimen's field
  double offset = 0.0;        ///< V at field 0
  double noise_rms = 0.0;     ///< V, white Gaussian noise on the output
  double bandwidth = 0.0;     ///< Hz, -3 dB frequency of the first-order response; 0 = unlimited (no filter)
  double output_min = -10.0;  ///< V, the output is clamped to [output_min, output_max]
  double output_max = 10.0;   ///< V
  SpecimenConfig specimen;

  /// Throws xystage_params::ConfigError naming the field ("bandwidth", "specimen.grating.pitch").
  void validate() const;
};

class Detector {
 public:
  /// Throws xystage_params::ConfigError for an invalid configuration or sample period.
  Detector(const DetectorConfig& config, double sample_period, std::uint64_t seed);

  // ---- not real-time safe ----
  const DetectorConfig& config() const { return config_; }
  const Specimen& specimen() const { return *specimen_; }
  /// The filter's pole a = exp(-2 pi bandwidth Ts).
  double pole() const { return pole_; }

  // ---- real-time safe ----
  /// Settles the output at the field under `true_position` (the stage has rested there) and reseeds the noise.
  void reset(const AxisArray& true_position) noexcept;
  /// One sample: the filter advances with the field at `true_position`; returns its output plus noise (V, clamped).
  double read(const AxisArray& true_position) noexcept;
  /// The filter advances one sample period without a reading (samples the loop skipped).
  void advance(const AxisArray& true_position) noexcept;
  /// Noise-free filter output (V, unclamped), for tests.
  double filtered() const noexcept { return state_; }

 private:
  double input(const AxisArray& p) const noexcept { return config_.gain * specimen_->at(p[0], p[1]) + config_.offset; }

  DetectorConfig config_;
  std::unique_ptr<Specimen> specimen_;
  double pole_ = 0.0;
  std::uint64_t seed_;
  std::mt19937_64 random_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double state_ = 0.0;
};

}  // namespace xystage_driver
