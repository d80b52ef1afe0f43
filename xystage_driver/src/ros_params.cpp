#include "xystage_driver/ros_params.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include <XmlRpcValue.h>

namespace xystage_driver {

namespace {
const char* typeName(XmlRpc::XmlRpcValue::Type t) {
  switch (t) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return "a boolean";
    case XmlRpc::XmlRpcValue::TypeInt: return "an integer";
    case XmlRpc::XmlRpcValue::TypeDouble: return "a number";
    case XmlRpc::XmlRpcValue::TypeString: return "a string";
    case XmlRpc::XmlRpcValue::TypeArray: return "a list";
    case XmlRpc::XmlRpcValue::TypeStruct: return "a dictionary";
    default: return "an unsupported type";
  }
}

bool toDouble(XmlRpc::XmlRpcValue& v, double* out) {
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return *out = static_cast<double>(v), true;
  if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return *out = static_cast<int>(v), true;
  if (v.getType() == XmlRpc::XmlRpcValue::TypeString) {
    // YAML 1.1 (rosparam) reads "4.794e4" (exponent without sign) as a string: accept a string that is
    // entirely a number.
    const std::string text = static_cast<std::string>(v);
    char* end = nullptr;
    const double d = std::strtod(text.c_str(), &end);
    if (!text.empty() && end == text.c_str() + text.size()) return *out = d, true;
  }
  return false;
}
}  // namespace

void ParamReader::fail(const std::string& key, const std::string& what) const {
  throw ParamError("parameter " + fullName(key) + ": " + what);
}

static XmlRpc::XmlRpcValue fetch(const ros::NodeHandle& nh, const ParamReader& reader, const std::string& key) {
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam(key, value)) reader.fail(key, "missing (required; see config/driver.yaml and config/simulator.yaml)");
  return value;
}

double ParamReader::getDouble(const std::string& key) const {
  XmlRpc::XmlRpcValue v = fetch(nh_, *this, key);
  double d = 0.0;
  if (!toDouble(v, &d)) fail(key, std::string("must be a number, got ") + typeName(v.getType()));
  if (!std::isfinite(d)) fail(key, "must be finite");
  return d;
}

int ParamReader::getInt(const std::string& key) const {
  XmlRpc::XmlRpcValue v = fetch(nh_, *this, key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeInt) fail(key, std::string("must be an integer, got ") + typeName(v.getType()));
  return static_cast<int>(v);
}

bool ParamReader::getBool(const std::string& key) const {
  XmlRpc::XmlRpcValue v = fetch(nh_, *this, key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean) fail(key, std::string("must be true or false, got ") + typeName(v.getType()));
  return static_cast<bool>(v);
}

std::string ParamReader::getString(const std::string& key) const {
  XmlRpc::XmlRpcValue v = fetch(nh_, *this, key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeString) fail(key, std::string("must be a string, got ") + typeName(v.getType()));
  return static_cast<std::string>(v);
}

std::vector<double> ParamReader::getDoubles(const std::string& key, int size) const {
  XmlRpc::XmlRpcValue v = fetch(nh_, *this, key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) fail(key, std::string("must be a list of numbers, got ") + typeName(v.getType()));
  if (size >= 0 && v.size() != size) fail(key, "must have " + std::to_string(size) + " elements, got " + std::to_string(v.size()));
  std::vector<double> out(v.size());
  for (int i = 0; i < v.size(); ++i) {
    if (!toDouble(v[i], &out[i]) || !std::isfinite(out[i])) fail(key, "element " + std::to_string(i) + " must be a finite number");
  }
  return out;
}

std::vector<int> ParamReader::getInts(const std::string& key, int size) const {
  XmlRpc::XmlRpcValue v = fetch(nh_, *this, key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) fail(key, std::string("must be a list of integers, got ") + typeName(v.getType()));
  if (size >= 0 && v.size() != size) fail(key, "must have " + std::to_string(size) + " elements, got " + std::to_string(v.size()));
  std::vector<int> out(v.size());
  for (int i = 0; i < v.size(); ++i) {
    if (v[i].getType() != XmlRpc::XmlRpcValue::TypeInt) fail(key, "element " + std::to_string(i) + " must be an integer");
    out[i] = static_cast<int>(v[i]);
  }
  return out;
}

AxisArray ParamReader::getAxisArray(const std::string& key) const {
  const std::vector<double> v = getDoubles(key, kAxisCount);
  return {v[0], v[1]};
}

double ParamReader::getDouble(const std::string& key, double fallback, std::vector<std::string>* used_defaults) const {
  if (!has(key)) {
    if (used_defaults) {
      std::ostringstream s;
      s << fullName(key) << " = " << fallback << " (default)";
      used_defaults->push_back(s.str());
    }
    return fallback;
  }
  return getDouble(key);
}

int ParamReader::getInt(const std::string& key, int fallback, std::vector<std::string>* used_defaults) const {
  if (!has(key)) {
    if (used_defaults) used_defaults->push_back(fullName(key) + " = " + std::to_string(fallback) + " (default)");
    return fallback;
  }
  return getInt(key);
}

bool ParamReader::getBool(const std::string& key, bool fallback, std::vector<std::string>* used_defaults) const {
  if (!has(key)) {
    if (used_defaults) used_defaults->push_back(fullName(key) + " = " + (fallback ? "true" : "false") + " (default)");
    return fallback;
  }
  return getBool(key);
}

// ------------------------------------------------------------------------------------------------

std::array<TransferFunction, kAxisCount> loadNominalPlants(const ParamReader& nominal_plant) {
  auto load = [&](const std::string& axis) {
    const ParamReader p = nominal_plant.child(axis);
    const std::vector<double> num = p.getDoubles("numerator", -1);
    const std::vector<double> den = p.getDoubles("denominator", -1);
    try {
      return TransferFunction(num, den);
    } catch (const std::exception& e) {
      p.fail("numerator", std::string("with denominator: ") + e.what());
    }
  };
  return {load("x"), load("y")};
}

DeviceLimits loadStageLimits(const ParamReader& stage) {
  DeviceLimits l;
  l.voltage_min = stage.getAxisArray("voltage_min");
  l.voltage_max = stage.getAxisArray("voltage_max");
  l.travel_min = stage.getAxisArray("travel_min");
  l.travel_max = stage.getAxisArray("travel_max");
  for (int a = 0; a < kAxisCount; ++a) {
    if (!(l.voltage_max[a] > l.voltage_min[a])) stage.fail("voltage_max", "must exceed voltage_min on every axis");
    if (!(l.travel_max[a] > l.travel_min[a])) stage.fail("travel_max", "must exceed travel_min on every axis");
  }
  return l;
}

std::array<AxisCalibration, kAxisCount> loadCalibration(const ParamReader& calibration) {
  std::array<AxisCalibration, kAxisCount> c{};
  const char* names[kAxisCount] = {"x", "y"};
  for (int a = 0; a < kAxisCount; ++a) {
    const ParamReader p = calibration.child(names[a]);
    c[a].sensor_gain = p.getDouble("sensor_gain");
    c[a].sensor_offset = p.getDouble("sensor_offset");
    c[a].output_gain = p.getDouble("output_gain");
    c[a].output_offset = p.getDouble("output_offset");
    if (c[a].sensor_gain == 0.0) p.fail("sensor_gain", "must be non-zero (m/V)");
    if (c[a].output_gain == 0.0) p.fail("output_gain", "must be non-zero (V/V)");
  }
  return c;
}

SimulatorConfig loadSimulatorConfig(const ParamReader& sim, const ParamReader& nominal_plant, const DeviceLimits& limits,
                                    const std::array<AxisCalibration, kAxisCount>& calibration, double sample_period) {
  SimulatorConfig c;
  c.sample_period = sample_period;
  const int seed = sim.getInt("seed");
  if (seed < 0) sim.fail("seed", "must be >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  c.nominal = loadNominalPlants(nominal_plant);
  c.limits = limits;
  c.calibration = calibration;

  const ParamReader mismatch = sim.child("mismatch");
  c.mismatch.enabled = mismatch.getBool("enabled");
  c.mismatch.dc_gain = mismatch.getDouble("dc_gain");
  c.mismatch.pole_shift = mismatch.getDouble("pole_shift");
  c.mismatch.zero_shift = mismatch.getDouble("zero_shift");
  for (const char* key : {"dc_gain", "pole_shift", "zero_shift"}) {
    const double v = mismatch.getDouble(key);
    if (!(v >= 0.0 && v < 0.5)) mismatch.fail(key, "must be a relative change in [0, 0.5), got " + std::to_string(v));
  }

  c.cross_coupling.enabled = sim.child("cross_coupling").getBool("enabled");
  const ParamReader cross_db = nominal_plant.child("cross_coupling_db");
  c.cross_coupling.yx_db = cross_db.getDouble("yx");
  c.cross_coupling.xy_db = cross_db.getDouble("xy");
  if (c.cross_coupling.yx_db >= 0.0) cross_db.fail("yx", "must be < 0 dB");
  if (c.cross_coupling.xy_db >= 0.0) cross_db.fail("xy", "must be < 0 dB");

  const ParamReader hysteresis = sim.child("hysteresis");
  c.hysteresis.enabled = hysteresis.getBool("enabled");
  c.hysteresis.loop_width = hysteresis.getDouble("loop_width");
  c.hysteresis.operators = hysteresis.getInt("operators");
  if (!(c.hysteresis.loop_width >= 0.0 && c.hysteresis.loop_width < 1.0 / 3.0))
    hysteresis.fail("loop_width", "must be in [0, 1/3) of the stroke, got " + std::to_string(c.hysteresis.loop_width));
  if (c.hysteresis.operators < 1 || c.hysteresis.operators > HysteresisOperator::kMaxOperators)
    hysteresis.fail("operators", "must be in 1.." + std::to_string(HysteresisOperator::kMaxOperators));

  const ParamReader creep = sim.child("creep");
  c.creep.enabled = creep.getBool("enabled");
  c.creep.per_decade = creep.getDouble("per_decade");
  c.creep.tau_min = creep.getDouble("tau_min");
  c.creep.tau_max = creep.getDouble("tau_max");
  c.creep.reference_time = creep.getDouble("reference_time");
  if (c.creep.per_decade < 0.0) creep.fail("per_decade", "must be >= 0");
  if (!(c.creep.tau_min > 0.0)) creep.fail("tau_min", "must be > 0 s");
  if (!(c.creep.tau_max >= c.creep.tau_min) || c.creep.tau_max / c.creep.tau_min > 1e7)
    creep.fail("tau_max", "must be >= tau_min and within 7 decades of it");
  if (!(c.creep.reference_time > 0.0)) creep.fail("reference_time", "must be > 0 s");

  const ParamReader noise = sim.child("noise");
  c.noise.enabled = noise.getBool("enabled");
  c.noise.position_rms = noise.getDouble("position_rms");
  if (c.noise.position_rms < 0.0) noise.fail("position_rms", "must be >= 0 m");

  const ParamReader quant = sim.child("quantisation");
  c.quantisation.enabled = quant.getBool("enabled");
  c.quantisation.dac_bits = quant.getInt("dac_bits");
  c.quantisation.adc_bits = quant.getInt("adc_bits");
  const AxisArray dac = quant.getAxisArray("dac_range");
  const AxisArray adc = quant.getAxisArray("adc_range");
  c.quantisation.dac_min = dac[0], c.quantisation.dac_max = dac[1];
  c.quantisation.adc_min = adc[0], c.quantisation.adc_max = adc[1];
  if (c.quantisation.dac_bits < 1 || c.quantisation.dac_bits > 31) quant.fail("dac_bits", "must be in 1..31");
  if (c.quantisation.adc_bits < 1 || c.quantisation.adc_bits > 31) quant.fail("adc_bits", "must be in 1..31");
  if (!(dac[1] > dac[0])) quant.fail("dac_range", "must be [min, max] with max > min (V)");
  if (!(adc[1] > adc[0])) quant.fail("adc_range", "must be [min, max] with max > min (V)");

  const ParamReader saturation = sim.child("saturation");
  c.saturation.voltage = saturation.getBool("voltage");
  c.saturation.travel = saturation.getBool("travel");
  c.initial_voltage = sim.getAxisArray("initial_voltage");
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    sim.fail("", e.what());
  }
  return c;
}

LoopConfig loadLoopConfig(const ParamReader& driver, const DeviceLimits& limits) {
  LoopConfig c;
  c.sample_period = driver.getDouble("sample_period");
  if (!(c.sample_period > 0.0 && c.sample_period < 1.0)) driver.fail("sample_period", "must be in (0, 1) s");
  const std::string pacing = driver.getString("pacing");
  try {
    c.pacing = parsePacing(pacing);
  } catch (const std::invalid_argument& e) {
    driver.fail("pacing", e.what());
  }
  c.lockstep_max_speed = driver.getDouble("lockstep_max_speed");
  if (c.lockstep_max_speed < 0.0) driver.fail("lockstep_max_speed", "must be >= 0 (0 = unbounded)");
  const int ring = driver.getInt("ring_capacity");
  if (ring < 2) driver.fail("ring_capacity", "must be >= 2 samples");
  c.ring_capacity = static_cast<std::size_t>(ring);

  const ParamReader rt = driver.child("realtime");
  c.realtime_priority = rt.getBool("sched_fifo");
  c.priority = rt.getInt("priority");
  c.lock_memory = rt.getBool("lock_memory");
  c.cpu = rt.getInt("cpu");
  c.spin_margin = rt.getDouble("spin_margin");
  if (c.priority < 1 || c.priority > 99) rt.fail("priority", "must be in 1..99");
  if (c.spin_margin < 0.0 || c.spin_margin >= c.sample_period) rt.fail("spin_margin", "must be in [0, sample_period) s");

  const ParamReader safety = driver.child("safety");
  c.safety.voltage_min = limits.voltage_min;
  c.safety.voltage_max = limits.voltage_max;
  c.safety.slew_rate = safety.getDouble("slew_rate");
  const double margin = safety.getDouble("position_margin");
  if (c.safety.slew_rate < 0.0) safety.fail("slew_rate", "must be >= 0 V/s (0 = off)");
  if (margin < 0.0) safety.fail("position_margin", "must be >= 0 m");
  for (int a = 0; a < kAxisCount; ++a) {
    c.safety.position_min[a] = limits.travel_min[a] - margin;
    c.safety.position_max[a] = limits.travel_max[a] + margin;
  }
  const int stuck = safety.getInt("stuck_samples");
  if (stuck < 0) safety.fail("stuck_samples", "must be >= 0 (0 = off)");
  c.safety.stuck_samples = static_cast<std::uint32_t>(stuck);
  c.safety.stuck_command_change = safety.getDouble("stuck_command_change");
  c.safety.controller_timeout = safety.getDouble("controller_timeout");
  if (c.safety.stuck_command_change < 0.0) safety.fail("stuck_command_change", "must be >= 0 V");
  if (c.safety.controller_timeout < 0.0) safety.fail("controller_timeout", "must be >= 0 s");
  c.safety.oscillation_swing = safety.getDouble("oscillation_swing");
  if (c.safety.oscillation_swing < 0.0) safety.fail("oscillation_swing", "must be >= 0 V (0 = off)");
  const int reversals = safety.getInt("oscillation_reversals");
  if (reversals < 2 || reversals > static_cast<int>(kMaxOscillationReversals))
    safety.fail("oscillation_reversals", "must be in 2.." + std::to_string(kMaxOscillationReversals));
  c.safety.oscillation_reversals = static_cast<std::uint32_t>(reversals);
  c.safety.oscillation_window = safety.getDouble("oscillation_window");
  c.initial_voltage = driver.getAxisArray("initial_voltage");
  const ParamReader stop = driver.child("stop");
  c.stop_ramp_time = stop.getDouble("ramp_time");
  if (c.stop_ramp_time < 0.0) stop.fail("ramp_time", "must be >= 0 s (0 = hold the last command)");
  c.rest_voltage = stop.getAxisArray("rest_voltage");
  for (int a = 0; a < kAxisCount; ++a) {
    if (c.rest_voltage[a] < limits.voltage_min[a] || c.rest_voltage[a] > limits.voltage_max[a]) {
      stop.fail("rest_voltage", "must lie in stage/voltage_min..voltage_max");
    }
  }
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    driver.fail("", e.what());
  }
  return c;
}

ComediConfig loadComediConfig(const ParamReader& comedi, const DeviceLimits& limits,
                              const std::array<AxisCalibration, kAxisCount>& calibration) {
  ComediConfig c;
  c.device_file = comedi.getString("device_file");
  c.ai_subdevice = comedi.getInt("ai_subdevice");
  c.ao_subdevice = comedi.getInt("ao_subdevice");
  const std::vector<int> ai = comedi.getInts("ai_channels", kAxisCount);
  const std::vector<int> ao = comedi.getInts("ao_channels", kAxisCount);
  c.ai_channels = {ai[0], ai[1]};
  c.ao_channels = {ao[0], ao[1]};
  c.ai_range = comedi.getInt("ai_range");
  c.ao_range = comedi.getInt("ao_range");
  const AxisArray span = comedi.getAxisArray("ai_span");
  c.ai_min = span[0], c.ai_max = span[1];
  c.ai_aref = comedi.getString("ai_aref");
  c.ao_aref = comedi.getString("ao_aref");
  c.calibration = comedi.getString("calibration");
  c.calibration_file = comedi.getString("calibration_file");
  c.limits = limits;
  c.axes = calibration;
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    comedi.fail("", e.what());
  }
  return c;
}

}  // namespace xystage_driver
