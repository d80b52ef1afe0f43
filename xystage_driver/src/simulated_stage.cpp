#include "xystage_driver/simulated_stage.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "xystage_params/config_error.h"

namespace xystage_driver {

TransferFunction paperPlantSi(int axis) {
  const TransferFunction um = axis == kAxisX ? TransferFunction::paperGxx() : TransferFunction::paperGyy();
  std::vector<double> num = um.numerator();
  for (double& c : num) c *= 1e-6;  // um/V -> m/V
  return TransferFunction(num, um.denominator());
}

using xystage_params::element;
using xystage_params::nested;
using xystage_params::require;
using xystage_params::requireRelated;

// Field names are SimulatorConfig's own; the loader (ros_params.cpp) maps them to config/simulator.yaml,
// plant.yaml and stage.yaml. The operators' constructors keep their own checks for direct use.
void SimulatorConfig::validate() const {
  require(std::isfinite(sample_period) && sample_period > 0.0, "sample_period", "must be > 0 s");
  for (const auto& [field, v] : {std::pair<const char*, double>{"mismatch.dc_gain", mismatch.dc_gain},
                                 std::pair<const char*, double>{"mismatch.pole_shift", mismatch.pole_shift},
                                 std::pair<const char*, double>{"mismatch.zero_shift", mismatch.zero_shift}}) {
    require(v >= 0.0 && v < 0.5, field, "must be a relative change in [0, 0.5)");
  }
  require(cross_coupling.yx_db < 0.0, "cross_coupling.yx_db", "must be < 0 dB");
  require(cross_coupling.xy_db < 0.0, "cross_coupling.xy_db", "must be < 0 dB");
  require(hysteresis.loop_width >= 0.0 && hysteresis.loop_width < 1.0 / 3.0, "hysteresis.loop_width",
          "must be in [0, 1/3) of the stroke");
  require(hysteresis.operators >= 1 && hysteresis.operators <= HysteresisOperator::kMaxOperators,
          "hysteresis.operators", "must be in 1.." + std::to_string(HysteresisOperator::kMaxOperators));
  require(creep.per_decade >= 0.0, "creep.per_decade", "must be >= 0");
  require(creep.tau_min > 0.0, "creep.tau_min", "must be > 0 s");
  requireRelated(creep.tau_max >= creep.tau_min && creep.tau_max / creep.tau_min <= 1e7,
                 {"creep.tau_max", "creep.tau_min"}, "tau_max must be >= tau_min and within 7 decades of it");
  require(creep.reference_time > 0.0, "creep.reference_time", "must be > 0 s");
  require(std::isfinite(noise.position_rms) && noise.position_rms >= 0.0, "noise.position_rms", "must be >= 0 m");
  require(quantisation.dac_bits >= 1 && quantisation.dac_bits <= 31, "quantisation.dac_bits", "must be in 1..31");
  require(quantisation.adc_bits >= 1 && quantisation.adc_bits <= 31, "quantisation.adc_bits", "must be in 1..31");
  requireRelated(quantisation.dac_max > quantisation.dac_min, {"quantisation.dac_max", "quantisation.dac_min"},
                 "must be [min, max] with max > min (V)");
  requireRelated(quantisation.adc_max > quantisation.adc_min, {"quantisation.adc_max", "quantisation.adc_min"},
                 "must be [min, max] with max > min (V)");
  nested("limits.", [&] { limits.validate(); });
  for (int a = 0; a < kAxisCount; ++a) {
    // The true plant's poles are the nominal's scaled in magnitude (mismatch): stable iff the nominal is.
    nested(element("nominal", a) + ".", [&] { requireStablePlant(nominal[a]); });
    nested(element("calibration", a) + ".", [&] { calibration[a].validate(); });
    require(std::isfinite(initial_voltage[a]), element("initial_voltage", a), "must be finite (V)");
  }
  nested("detector.", [&] { detector.validate(); });
  validateSimulatedAuxInputs(aux_inputs, detector.enabled);
}

SimulatorConfig SimulatorConfig::ideal() {
  SimulatorConfig c;
  c.mismatch.enabled = false;
  c.cross_coupling.enabled = false;
  c.hysteresis.enabled = false;
  c.creep.enabled = false;
  c.noise.enabled = false;
  c.quantisation.enabled = false;
  c.saturation.voltage = false;
  c.saturation.travel = false;
  return c;
}

SimulatedStage::SimulatedStage(const SimulatorConfig& config)
    : config_(config),
      true_plant_(config.nominal),
      noise_random_(config.seed ^ 0x9e3779b97f4a7c15ull),
      aux_(config.aux_inputs, config.detector, config.sample_period, config.seed ^ 0xd1b54a32d192ed03ull) {
  config_.validate();
  std::mt19937_64 mismatch_random(config_.seed);
  for (int a = 0; a < kAxisCount; ++a) {
    true_plant_[a] = perturbTransferFunction(config_.nominal[a], config_.mismatch, mismatch_random);
    plant_[a] = DiscreteStateSpace::zeroOrderHold(true_plant_[a], config_.sample_period);
    if (config_.hysteresis.enabled) {
      hysteresis_[a] = HysteresisOperator(config_.hysteresis.loop_width, config_.hysteresis.operators,
                                          config_.limits.voltage_min[a], config_.limits.voltage_max[a]);
    }
    if (config_.creep.enabled) {
      creep_[a] = CreepOperator(config_.creep.per_decade, config_.creep.tau_min, config_.creep.tau_max,
                                config_.creep.reference_time, config_.sample_period);
    }
  }
  if (config_.cross_coupling.enabled) {
    cross_[kAxisY] = std::pow(10.0, config_.cross_coupling.yx_db / 20.0);  // Y from X
    cross_[kAxisX] = std::pow(10.0, config_.cross_coupling.xy_db / 20.0);  // X from Y
  }
  dac_ = Quantiser(config_.quantisation.dac_bits, config_.quantisation.dac_min, config_.quantisation.dac_max);
  adc_ = Quantiser(config_.quantisation.adc_bits, config_.quantisation.adc_min, config_.quantisation.adc_max);
  resetPlant();
}

void SimulatedStage::resetPlant() {
  noise_random_.seed(config_.seed ^ 0x9e3779b97f4a7c15ull);
  normal_.reset();
  samples_.store(0, std::memory_order_relaxed);
  for (int a = 0; a < kAxisCount; ++a) {
    plant_[a].reset();
    double u = config_.initial_voltage[a];
    if (config_.saturation.voltage) u = std::clamp(u, config_.limits.voltage_min[a], config_.limits.voltage_max[a]);
    applied_[a] = u;
    double v = u;
    if (config_.hysteresis.enabled) {
      hysteresis_[a].reset();
      v = hysteresis_[a].apply(u);
    }
    if (config_.creep.enabled) creep_[a].settle(v);
    plant_input_[a] = v;
    plant_[a].setSteadyState(v);
    sensor_state_[a] = SensorFaultState{};
  }
  aux_.reset(truePosition());
}

bool SimulatedStage::open(std::string* /*why_not*/) {
  resetPlant();
  open_ = true;
  return true;
}

std::string SimulatedStage::description() const {
  std::ostringstream s;
  s << "simulator (seed " << config_.seed << ")";
  return s.str();
}

bool SimulatedStage::injectFault(const FaultInjection& fault, std::string* why_not) {
  auto fail = [&](const std::string& m) {
    if (why_not) *why_not = m;
    return false;
  };
  if (fault.kind == FaultKind::kNone) {
    for (int a = 0; a < kAxisCount; ++a) {
      sensor_fault_[a].kind.store(0, std::memory_order_release);
      amplifier_fault_[a].kind.store(0, std::memory_order_release);
    }
    return true;
  }
  if (fault.axis < 0 || fault.axis >= kAxisCount) return fail("axis must be 0 (X) or 1 (Y)");
  if (!std::isfinite(fault.value)) return fail("fault value must be finite");
  if (fault.kind == FaultKind::kAmplifierSaturation && !(fault.value >= 0.0)) {
    return fail("value (the amplifier saturation voltage) must be >= 0 V, got " + std::to_string(fault.value) + " V");
  }
  const std::uint64_t now = samples_.load(std::memory_order_relaxed);
  const std::uint64_t until = fault.duration_samples == 0 ? 0 : now + fault.duration_samples;
  InjectedFault* slot = nullptr;
  switch (fault.kind) {
    case FaultKind::kSensorNan:
    case FaultKind::kSensorStuck:
    case FaultKind::kSensorJump:
    case FaultKind::kSensorDropout:
      slot = &sensor_fault_[fault.axis];
      break;
    case FaultKind::kAmplifierSaturation:
      slot = &amplifier_fault_[fault.axis];
      break;
    default:
      return fail("controller stall and loop overrun are injected into the loop, not the device");
  }
  slot->kind.store(0, std::memory_order_release);  // disarm while the fields change
  slot->value.store(fault.value, std::memory_order_relaxed);
  slot->until_sample.store(until, std::memory_order_relaxed);
  slot->kind.store(static_cast<std::uint8_t>(fault.kind), std::memory_order_release);
  return true;
}

AxisArray SimulatedStage::truePosition() const noexcept {
  const AxisArray direct{plant_[kAxisX].output(plant_input_[kAxisX]), plant_[kAxisY].output(plant_input_[kAxisY])};
  AxisArray y;
  for (int a = 0; a < kAxisCount; ++a) {
    y[a] = direct[a] + cross_[a] * direct[1 - a];
    if (config_.saturation.travel) y[a] = std::clamp(y[a], config_.limits.travel_min[a], config_.limits.travel_max[a]);
  }
  return y;
}

namespace {
// Active kind of an injected fault, honouring its expiry (read on the loop thread).
template <typename Slot>
FaultKind activeFault(const Slot& slot, std::uint64_t now, double* value) {
  const auto kind = static_cast<FaultKind>(slot.kind.load(std::memory_order_acquire));
  if (kind == FaultKind::kNone) return kind;
  const std::uint64_t until = slot.until_sample.load(std::memory_order_relaxed);
  if (until != 0 && now >= until) return FaultKind::kNone;
  *value = slot.value.load(std::memory_order_relaxed);
  return kind;
}
}  // namespace

bool SimulatedStage::read(DeviceReading& reading) noexcept {
  reading.status = fault::kNone;
  if (!open_) {
    reading.status = fault::kDeviceError;
    return false;
  }
  const std::uint64_t now = samples_.load(std::memory_order_relaxed);
  const AxisArray true_position = truePosition();
  for (int a = 0; a < kAxisCount; ++a) {
    const AxisCalibration& cal = config_.calibration[a];
    double y = true_position[a];
    if (config_.noise.enabled) y += config_.noise.position_rms * normal_(noise_random_);
    double volts = (y - cal.sensor_offset) / cal.sensor_gain;
    if (config_.quantisation.enabled) volts = adc_.apply(volts);
    double fault_value = 0.0;
    const FaultKind kind = activeFault(sensor_fault_[a], now, &fault_value);
    if (kind == FaultKind::kSensorDropout) volts = 0.0;
    double position = cal.sensor_gain * volts + cal.sensor_offset;
    SensorFaultState& state = sensor_state_[a];
    if (kind == FaultKind::kSensorStuck) {
      if (!state.stuck_valid) state.stuck_valid = true, state.stuck_value = position;
      position = state.stuck_value;
    } else {
      state.stuck_valid = false;
    }
    if (kind == FaultKind::kSensorJump) position += fault_value;
    if (kind == FaultKind::kSensorNan) position = std::numeric_limits<double>::quiet_NaN();
    reading.position[a] = position;
  }
  if (aux_.active()) aux_.read(true_position, reading.aux);  // the detector sees the true position
  return true;
}

bool SimulatedStage::write(const AxisArray& voltage) noexcept {
  if (!open_) return false;
  const std::uint64_t now = samples_.load(std::memory_order_relaxed);
  for (int a = 0; a < kAxisCount; ++a) {
    const AxisCalibration& cal = config_.calibration[a];
    double u = cal.output_gain * voltage[a] + cal.output_offset;
    if (!std::isfinite(u)) u = applied_[a];  // a DAC cannot output NaN; keep the last level
    if (config_.quantisation.enabled) u = dac_.apply(u);
    if (config_.saturation.voltage) u = std::clamp(u, config_.limits.voltage_min[a], config_.limits.voltage_max[a]);
    double limit = 0.0;
    if (activeFault(amplifier_fault_[a], now, &limit) == FaultKind::kAmplifierSaturation) u = std::min(u, limit);
    applied_[a] = u;
    double v = u;
    if (config_.hysteresis.enabled) v = hysteresis_[a].apply(v);
    if (config_.creep.enabled) v = creep_[a].apply(v);
    plant_input_[a] = v;
    plant_[a].step(v);
  }
  samples_.store(now + 1, std::memory_order_relaxed);
  return true;
}

void SimulatedStage::elapse(std::uint64_t periods) noexcept {
  if (!open_) return;
  periods = std::min(periods, kMaxElapsePeriods);
  for (std::uint64_t k = 0; k < periods; ++k) {
    if (aux_.active()) aux_.advance(truePosition());  // the skipped sample's position, before the plant moves on
    for (int a = 0; a < kAxisCount; ++a) {
      double v = applied_[a];  // the amplifier holds its input; hysteresis and creep see it held
      if (config_.hysteresis.enabled) v = hysteresis_[a].apply(v);
      if (config_.creep.enabled) v = creep_[a].apply(v);
      plant_input_[a] = v;
      plant_[a].step(v);
    }
  }
  samples_.fetch_add(periods, std::memory_order_relaxed);
}

}  // namespace xystage_driver
