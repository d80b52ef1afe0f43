#include "xystage_driver/ros/ros_params.h"

#include <stdexcept>
#include <string>
#include <vector>

#include "xystage_driver/plant_effects.h"

namespace xystage_driver {

using xystage_params::Bindings;
using xystage_params::element;
using xystage_params::Section;

namespace {
const char* const kAxisNames[kAxisCount] = {"x", "y"};

std::string withoutDot(const std::string& prefix) {
  return !prefix.empty() && prefix.back() == '.' ? prefix.substr(0, prefix.size() - 1) : prefix;
}

// A [min, max] list key read into two fields: the struct's `<field>_min` and `<field>_max` are bound to it.
void getRange(const Section& s, const std::string& key, const std::string& field, double& min, double& max) {
  AxisArray range{};
  s.get(key, range, field + "_min");
  s.bind(key, field + "_max");
  min = range[0], max = range[1];
}

// The choice named by `text` (read from `key`), parsed; a name `parse` refuses (std::invalid_argument) fails the key
// with the parser's reason.
template <class Parse>
auto parsed(const Section& s, const std::string& key, const std::string& text, Parse parse) {
  try {
    return parse(text);
  } catch (const std::invalid_argument& e) {
    s.fail(key, e.what());
  }
}

void loadCalibration(const Section& driver, std::array<AxisCalibration, kAxisCount>& calibration) {
  for (int a = 0; a < kAxisCount; ++a) {
    const Section s = driver.child("calibration").child(kAxisNames[a], element("calibration", a) + ".");
    s.get("sensor_gain", calibration[a].sensor_gain);
    s.get("sensor_offset", calibration[a].sensor_offset);
    s.get("output_gain", calibration[a].output_gain);
    s.get("output_offset", calibration[a].output_offset);
  }
}

void loadLoop(const Section& driver, LoopConfig& c) {
  driver.get("sample_period", c.sample_period);
  std::string pacing;
  driver.get("pacing", pacing, "loop.pacing");
  c.pacing = parsed(driver, "pacing", pacing, parsePacing);
  driver.get("lockstep_max_speed", c.lockstep_max_speed);
  std::string idle = lockstepIdleName(c.lockstep_idle);
  driver.optional("lockstep_idle", idle, "loop.lockstep_idle");
  c.lockstep_idle = parsed(driver, "lockstep_idle", idle, parseLockstepIdle);
  driver.optional("lockstep_idle_tail", c.lockstep_idle_tail);
  std::uint32_t ring = 0;
  driver.get("ring_capacity", ring);
  c.ring_capacity = ring;
  driver.get("initial_voltage", c.initial_voltage);

  const Section rt = driver.child("realtime", "loop.");
  rt.get("sched_fifo", c.realtime_priority, "loop.realtime_priority");
  rt.get("priority", c.priority);
  rt.get("lock_memory", c.lock_memory);
  rt.get("cpu", c.cpu);
  rt.get("spin_margin", c.spin_margin);
  std::string on_missed;
  rt.get("on_missed_deadline", on_missed);
  c.on_missed_deadline = parsed(rt, "on_missed_deadline", on_missed, parseMissedDeadlinePolicy);

  const Section safety = driver.child("safety", "loop.safety.");
  safety.get("slew_rate", c.safety.slew_rate);
  safety.get("stuck_samples", c.safety.stuck_samples);
  safety.get("stuck_command_change", c.safety.stuck_command_change);
  safety.get("controller_timeout", c.safety.controller_timeout);
  safety.get("oscillation_swing", c.safety.oscillation_swing);
  safety.get("oscillation_reversals", c.safety.oscillation_reversals);
  safety.get("oscillation_window", c.safety.oscillation_window);
  std::string estop_action = estopActionName(c.safety.estop_action);
  safety.optional("estop_action", estop_action);
  c.safety.estop_action = parsed(safety, "estop_action", estop_action, parseEStopAction);

  const Section stop = driver.child("stop", "loop.");
  stop.get("ramp_time", c.stop_ramp_time, "loop.stop_ramp_time");
  stop.get("rest_voltage", c.rest_voltage);
}

void loadDetector(const Section& sim, DetectorConfig& c);

void loadSimulator(const Section& sim, SimulatorConfig& c) {
  sim.get("seed", c.seed);
  sim.get("initial_voltage", c.initial_voltage);
  loadDetector(sim, c.detector);
  const Section mismatch = sim.child("mismatch");
  mismatch.get("enabled", c.mismatch.enabled);
  mismatch.get("dc_gain", c.mismatch.dc_gain);
  mismatch.get("pole_shift", c.mismatch.pole_shift);
  mismatch.get("zero_shift", c.mismatch.zero_shift);
  sim.child("cross_coupling").get("enabled", c.cross_coupling.enabled);
  const Section hysteresis = sim.child("hysteresis");
  hysteresis.get("enabled", c.hysteresis.enabled);
  hysteresis.get("loop_width", c.hysteresis.loop_width);
  hysteresis.get("operators", c.hysteresis.operators);
  const Section creep = sim.child("creep");
  creep.get("enabled", c.creep.enabled);
  creep.get("per_decade", c.creep.per_decade);
  creep.get("tau_min", c.creep.tau_min);
  creep.get("tau_max", c.creep.tau_max);
  creep.get("reference_time", c.creep.reference_time);
  const Section noise = sim.child("noise");
  noise.get("enabled", c.noise.enabled);
  noise.get("position_rms", c.noise.position_rms);
  const Section quant = sim.child("quantisation");
  quant.get("enabled", c.quantisation.enabled);
  quant.get("dac_bits", c.quantisation.dac_bits);
  quant.get("adc_bits", c.quantisation.adc_bits);
  getRange(quant, "dac_range", "simulator.quantisation.dac", c.quantisation.dac_min, c.quantisation.dac_max);
  getRange(quant, "adc_range", "simulator.quantisation.adc", c.quantisation.adc_min, c.quantisation.adc_max);
  const Section saturation = sim.child("saturation");
  saturation.get("voltage", c.saturation.voltage);
  saturation.get("travel", c.saturation.travel);
}

// simulator/detector: optional as a whole (absent = off, logged); when present every key but the unused
// shapes' is required.
void loadDetector(const Section& sim, DetectorConfig& c) {
  if (!sim.has("detector")) {
    sim.optional("detector", c.enabled, "simulator.detector.enabled");
    return;
  }
  const Section d = sim.child("detector");
  d.get("enabled", c.enabled);
  d.get("gain", c.gain);
  d.get("offset", c.offset);
  d.get("noise_rms", c.noise_rms);
  d.get("bandwidth", c.bandwidth);
  getRange(d, "output_range", "simulator.detector.output", c.output_min, c.output_max);
  const Section s = d.child("specimen");
  s.get("kind", c.specimen.kind);
  s.get("origin", c.specimen.origin);
  s.get("contrast", c.specimen.contrast);
  if (c.specimen.kind == "grating") {
    const Section g = s.child("grating");
    g.get("pitch", c.specimen.grating.pitch);
    g.get("duty", c.specimen.grating.duty);
    g.get("angle", c.specimen.grating.angle);
  } else if (c.specimen.kind == "checkerboard") {
    const Section b = s.child("checkerboard");
    b.get("square", c.specimen.checkerboard.square);
    b.get("angle", c.specimen.checkerboard.angle);
  } else if (c.specimen.kind == "emitters") {
    const Section e = s.child("emitters");
    e.get("positions", c.specimen.emitters.positions);
    e.get("sigma", c.specimen.emitters.sigma);
  } else if (c.specimen.kind == "image") {
    const Section i = s.child("image");
    i.get("file", c.specimen.image.file);
    i.get("pixel_size", c.specimen.image.pixel_size);
  }
}

// ~aux_inputs: a list of {name, channel, range, scale, offset, unit, source}; name and channel required.
void loadAuxInputs(const Section& driver, std::vector<AuxInputParams>& inputs) {
  if (!driver.has("aux_inputs")) {
    std::string none = "none";
    driver.optional("aux_inputs", none);  // logged: no auxiliary inputs
    return;
  }
  const int n = driver.size("aux_inputs");
  for (int i = 0; i < n; ++i) {
    const std::string name = element("aux_inputs", i);
    const Section s = driver.child(name, name + ".");
    AuxInputParams p;
    s.get("name", p.input.name);
    s.get("channel", p.input.channel);
    s.optional("range", p.input.range);
    s.optional("scale", p.input.scale);
    s.optional("offset", p.input.offset);
    s.optional("unit", p.input.unit);
    s.optional("source", p.source);
    inputs.push_back(p);
  }
}

void loadComedi(const Section& comedi, ComediConfig& c) {
  comedi.get("device_file", c.device_file);
  comedi.get("ai_subdevice", c.ai_subdevice);
  comedi.get("ao_subdevice", c.ao_subdevice);
  comedi.get("ai_channels", c.ai_channels);
  comedi.get("ao_channels", c.ao_channels);
  comedi.get("ai_range", c.ai_range);
  comedi.get("ao_range", c.ao_range);
  getRange(comedi, "ai_span", "comedi.ai", c.ai_min, c.ai_max);
  comedi.get("ai_aref", c.ai_aref);
  comedi.get("ao_aref", c.ao_aref);
  comedi.get("calibration", c.calibration);
  comedi.get("calibration_file", c.calibration_file);
  comedi.get("io", c.io);
  comedi.get("timing", c.timing);
  if (comedi.has("triggers")) {
    const Section triggers = comedi.child("triggers");
    triggers.optional("subdevice", c.triggers.subdevice);
    static const char* const kLines[trigger::kLineCount] = {"goal_active", "in_position", "line_start", "frame_start",
                                                            "pixel_clock"};
    for (int l = 0; l < trigger::kLineCount; ++l) {
      triggers.optional(kLines[l], c.triggers.lines[l], element("comedi.triggers.lines", l));
    }
  }
  if (comedi.has("estop")) {
    const Section estop = comedi.child("estop");
    estop.optional("source", c.estop.source);
    estop.optional("subdevice", c.estop.subdevice);
    estop.optional("channel", c.estop.channel);
    estop.optional("active_low", c.estop.active_low);
    estop.optional("threshold", c.estop.threshold);
  }
}
}  // namespace

std::array<TransferFunction, kAxisCount> loadNominalPlants(const Section& nominal_plant) {
  std::array<TransferFunction, kAxisCount> plants{paperPlantSi(kAxisX), paperPlantSi(kAxisY)};  // replaced below
  for (int a = 0; a < kAxisCount; ++a) {
    const Section axis = nominal_plant.child(kAxisNames[a]);
    std::vector<double> num, den;
    axis.get("numerator", num);
    axis.get("denominator", den);
    axis.bind("", element(withoutDot(nominal_plant.fieldPrefix()), a));
    if (!den.empty() && den.front() != 0.0 && num.size() > den.size()) {  // (a zero leading coefficient: below)
      axis.fail("numerator", "degree " + std::to_string(num.size() - 1) + " > the denominator's " +
                                 std::to_string(den.size() - 1) + ": the plant must be proper");
    }
    try {
      plants[a] = TransferFunction(num, den);
    } catch (const std::invalid_argument& e) {
      axis.fail("", std::string("numerator/denominator: ") + e.what());
    }
    try {
      requireStablePlant(plants[a]);
    } catch (const xystage_params::ConfigError& e) {
      axis.fail(e.fields().front(), e.rule());
    }
  }
  return plants;
}

DeviceLimits loadStageLimits(const Section& stage) {
  DeviceLimits l;
  stage.get("voltage_min", l.voltage_min);
  stage.get("voltage_max", l.voltage_max);
  stage.get("travel_min", l.travel_min);
  stage.get("travel_max", l.travel_max);
  stage.validate(l);
  return l;
}

DriverConfig loadDriverConfig(const xystage_params::ParamTree& tree, const std::string& driver_path) {
  Bindings b;
  DriverConfig c;
  const Section driver = tree.section(driver_path, &b);
  driver.get("backend", c.backend);
  const Section stage = tree.section("stage", &b, "stage.");
  c.stage = loadStageLimits(stage);
  stage.get("frame_id", c.frame_id, "frame_id");
  loadCalibration(driver, c.calibration);
  driver.child("safety", "").get("position_margin", c.position_margin);
  const Section loop = tree.section(driver_path, &b, "loop.");
  loadLoop(loop, c.loop);

  if (c.backend == "simulator") {
    loadSimulator(driver.child("simulator"), c.simulator);
    // The simulated stage's own plant (~simulator/plant, loaded by driver.launch from the shipped plant.yaml), not the
    // controller's nominal_plant: identifying the simulator must not change the stage it then controls.
    const std::string plant =
        driver.child("simulator").has("plant/nominal_plant") ? driver_path + "/simulator/plant/nominal_plant" : "nominal_plant";
    c.simulator.nominal = loadNominalPlants(tree.section(plant, &b, "simulator.nominal."));
    const Section cross = tree.section(plant + "/cross_coupling_db", &b, "simulator.cross_coupling.");
    cross.get("yx", c.simulator.cross_coupling.yx_db, "simulator.cross_coupling.yx_db");
    cross.get("xy", c.simulator.cross_coupling.xy_db, "simulator.cross_coupling.xy_db");
  } else if (c.backend == "comedi") {
    loadComedi(driver.child("comedi"), c.comedi);
  }

  loadAuxInputs(driver, c.aux_inputs);

  const Section publish = driver.child("publish");
  publish.get("state_rate", c.publish.state_rate);
  publish.get("joint_state_rate", c.publish.joint_state_rate);
  publish.get("samples_per_block", c.publish.samples_per_block);
  publish.get("clock_period", c.publish.clock_period);
  publish.get("diagnostic_period", c.publish.diagnostic_period);
  driver.optional("lockstep_start_on_subscriber", c.lockstep_start_on_subscriber);
  const Section recorder = driver.child("lockstep_recorder", "recorder_gate.");
  recorder.optional("max_lead", c.recorder_gate.max_lead);
  recorder.optional("stall_timeout", c.recorder_gate.stall_timeout);
  driver.child("open_loop", "exposure.")
      .optional("enabled", c.exposure.open_loop_enabled, "exposure.open_loop_enabled");
  driver.child("fault_injection", "exposure.")
      .optional("enabled", c.exposure.fault_injection_enabled, "exposure.fault_injection_enabled");
  const Section loss = driver.child("controller_loss", "exposure.");
  loss.optional("action", c.exposure.controller_loss_action, "exposure.controller_loss_action");
  loss.optional("shutdown_after", c.exposure.controller_loss_shutdown_after, "exposure.controller_loss_shutdown_after");
  const Section master = driver.child("master_loss", "master_loss.");
  master.optional("check_period", c.master_loss.check_period);
  master.optional("check_timeout", c.master_loss.check_timeout);
  master.optional("shutdown_after", c.master_loss.shutdown_after);

  // Fields copied by derive(): they report the keys they were copied from.
  c.derive();
  for (const char* k : {"voltage_min", "voltage_max"}) stage.bind(k, std::string("loop.safety.") + k);
  stage.bind("travel_min", "loop.safety.position_min");
  stage.bind("travel_max", "loop.safety.position_max");
  driver.bind("safety/position_margin", "loop.safety.position_min");
  driver.bind("safety/position_margin", "loop.safety.position_max");
  driver.bind("sample_period", "simulator.sample_period");
  tree.validate(c, b);
  return c;
}

}  // namespace xystage_driver
