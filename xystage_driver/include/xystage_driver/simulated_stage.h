// The default Device: a simulator of the paper's stage. Per axis the amplifier input voltage goes
//   DAC quantisation/saturation -> (injected amplifier limit) -> hysteresis -> creep
//   -> "true" linear plant (Eqs. (37)-(38) with seeded mismatch, ZOH at the sample period)
// and the two axes are summed with cross-coupling (Gyx = k_yx Gxx, Gxy = k_xy Gyy, Fig. 18), clamped to
// the mechanical travel, measured with Gaussian sensor noise and quantised by the ADC. Every effect can be
// switched off; with all of them off the stage is exactly the nominal Eqs. (37)-(38).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <random>
#include <string>

#include "xystage_driver/aux_inputs.h"
#include "xystage_driver/device.h"
#include "xystage_driver/linear_plant.h"
#include "xystage_driver/plant_effects.h"

namespace xystage_driver {

/// Eq. (37) (axis X) or Eq. (38) (axis Y) in SI units, m/V (the paper's um/V numerator times 1e-6).
TransferFunction paperPlantSi(int axis);

/// Every parameter of the simulator (config/simulator.yaml). SI units.
struct SimulatorConfig {
  double sample_period = 5.0e-5;  ///< s
  std::uint64_t seed = 1;         ///< same seed => bit-identical run

  /// Nominal plants (m/V) the mismatch perturbs; default Eqs. (37)-(38) (config/plant.yaml).
  std::array<TransferFunction, kAxisCount> nominal{paperPlantSi(kAxisX), paperPlantSi(kAxisY)};

  MismatchConfig mismatch;

  struct CrossCoupling {
    bool enabled = true;
    double yx_db = -50.0;  ///< dB, |Gyx| relative to |Gxx|
    double xy_db = -45.0;  ///< dB, |Gxy| relative to |Gyy|
  } cross_coupling;

  struct Hysteresis {
    bool enabled = true;
    double loop_width = 0.12;  ///< maximum open-loop loop width / stroke over the full voltage range
    int operators = 16;        ///< Prandtl-Ishlinskii play operators
  } hysteresis;

  struct Creep {
    bool enabled = true;
    double per_decade = 0.02;     ///< drift per decade of time, relative to the step
    double tau_min = 0.01;        ///< s
    double tau_max = 100.0;       ///< s
    double reference_time = 0.1;  ///< s after a step at which the creep-free DC gain is met
  } creep;

  struct Noise {
    bool enabled = true;
    double position_rms = 1.0e-9;  ///< m, capacitive sensor noise (white, Gaussian)
  } noise;

  struct Quantisation {
    bool enabled = true;
    int dac_bits = 16;                     ///< over [dac_min, dac_max]
    int adc_bits = 16;                     ///< over [adc_min, adc_max] of the sensor voltage
    double dac_min = 0.0, dac_max = 10.0;  ///< V
    double adc_min = 0.0, adc_max = 10.0;  ///< V
  } quantisation;

  struct Saturation {
    bool voltage = true;  ///< clamp the amplifier input to [limits.voltage_min, limits.voltage_max]
    bool travel = true;   ///< clamp the displacement to [limits.travel_min, limits.travel_max]
  } saturation;

  DeviceLimits limits;
  std::array<AxisCalibration, kAxisCount> calibration{};
  AxisArray initial_voltage{0.0, 0.0};  ///< V the stage has rested at before the start

  /// A specimen under the stage and a detector reading it (off by default); the aux inputs read it.
  DetectorConfig detector;
  /// Auxiliary inputs (driver ~aux_inputs, copied by DriverConfig::derive()); none by default.
  std::vector<AuxInputParams> aux_inputs;

  /// Every rule on these values. Throws xystage_params::ConfigError (a std::invalid_argument) naming the
  /// offending field(s) as paths in this struct ("hysteresis.loop_width", "limits.voltage_max[1]").
  void validate() const;
  /// Every non-ideal effect off (nominal linear plant only), e.g. for the paper comparison tests.
  static SimulatorConfig ideal();
};

class SimulatedStage final : public Device {
 public:
  /// Throws std::invalid_argument for an invalid configuration.
  explicit SimulatedStage(const SimulatorConfig& config);

  // ---- not real-time safe ----
  bool open(std::string* why_not) override;
  void close() noexcept override { open_ = false; }
  bool isOpen() const noexcept override { return open_; }
  std::string description() const override;
  const DeviceLimits& limits() const noexcept override { return config_.limits; }
  const AxisCalibration& calibration(int axis) const noexcept override { return config_.calibration[axis]; }
  std::vector<AuxInputConfig> auxInputs() const override { return aux_.configs(); }
  /// The detector model the aux inputs read, nullptr when off; for tests.
  const Detector* detector() const { return aux_.detector(); }
  /// Sensor faults (NaN, stuck, jump, dropout) and the amplifier limit; controller stall and loop
  /// overrun are FaultInjectingDevice's, which wraps this stage. kNone clears every injected fault of this device.
  bool injectFault(const FaultInjection& fault, std::string* why_not) override;

  /// The "true" plants after mismatch (m/V), for tests and reports.
  const TransferFunction& truePlant(int axis) const { return true_plant_[axis]; }
  const SimulatorConfig& config() const { return config_; }
  /// Cross-coupling gains k_yx, k_xy (linear), 0 when disabled.
  AxisArray crossCouplingGains() const { return cross_; }

  // ---- real-time safe ----
  bool read(DeviceReading& reading) noexcept override;
  bool write(const AxisArray& voltage) noexcept override;
  /// The plant advances `periods` samples holding the amplifier input it has (a zero-order hold, as in wall
  /// time), at most kMaxElapsePeriods of them: a longer stall (over 1 s) leaves the rest unsimulated rather than
  /// stall the loop further.
  void elapse(std::uint64_t periods) noexcept override;
  static constexpr std::uint64_t kMaxElapsePeriods = 20000;

  /// Noise-free, unquantised displacement (m) the sensor sees now; for tests.
  AxisArray truePosition() const noexcept;
  /// Voltage that actually reaches the amplifier after DAC quantisation and saturation (V).
  AxisArray appliedVoltage() const noexcept { return applied_; }
  /// Number of write() calls (plant samples advanced) since open().
  std::uint64_t sampleCount() const noexcept { return samples_.load(std::memory_order_relaxed); }

 private:
  struct InjectedFault {
    std::atomic<std::uint8_t> kind{0};
    std::atomic<double> value{0.0};
    std::atomic<std::uint64_t> until_sample{0};  // 0 = until cleared
  };
  struct SensorFaultState {
    bool stuck_valid = false;
    double stuck_value = 0.0;
  };

  void resetPlant();

  SimulatorConfig config_;
  std::array<TransferFunction, kAxisCount> true_plant_;
  std::array<DiscreteStateSpace, kAxisCount> plant_;
  std::array<HysteresisOperator, kAxisCount> hysteresis_;
  std::array<CreepOperator, kAxisCount> creep_;
  Quantiser dac_;
  Quantiser adc_;
  AxisArray cross_{0.0, 0.0};
  AxisArray applied_{0.0, 0.0};
  AxisArray plant_input_{0.0, 0.0};
  std::mt19937_64 noise_random_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::atomic<std::uint64_t> samples_{0};
  bool open_ = false;
  std::array<InjectedFault, kAxisCount> sensor_fault_;
  std::array<InjectedFault, kAxisCount> amplifier_fault_;
  std::array<SensorFaultState, kAxisCount> sensor_state_{};
  SimulatedAuxInputs aux_;
};

}  // namespace xystage_driver
