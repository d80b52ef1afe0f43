#include "controller_config.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <utility>


#include "xystage_control/control/gain_acceptance.h"
#include "xystage_control/control/gain_table.h"
#include "xystage_control/identification/hysteresis_fit.h"  // readHysteresisFile
#include "xystage_control/control/loop_design.h"
#include "xystage_driver/ros_params.h"  // loadNominalPlants, loadStageLimits
#include "xystage_params/ros_param_tree.h"

namespace xystage_control {

using xystage_params::Bindings;
using xystage_params::ConfigError;
using xystage_params::nested;
using xystage_params::Section;

namespace {

const char* const kAxisNames[2] = {"x", "y"};
constexpr double kHysteresisPlantTolerance = 0.01;  // relative G(0) difference a hysteresis file may have

void loadTrajectory(const Section& t, TrajectorySettings& s) {
  t.optional("voltage_headroom", s.voltage_headroom);
  t.optional("max_frequency", s.max_frequency);
  t.optional("max_harmonic_frequency", s.max_harmonic_frequency);
  t.optional("max_duration", s.max_duration);
  t.optional("default_step_duration", s.default_step_duration);
  // Counts are std::int64_t in the struct; the loader reads int.
  for (const auto& [key, field] :
       {std::pair<const char*, std::int64_t*>{"default_cycles", &s.default_cycles},
        std::pair<const char*, std::int64_t*>{"default_settling_cycles", &s.default_settling_cycles},
        std::pair<const char*, std::int64_t*>{"default_harmonics", &s.default_harmonics}}) {
    int v = static_cast<int>(*field);
    t.optional(key, v);
    *field = v;
  }
  t.optional("min_settling_time", s.min_settling_time);
  t.optional("approach_speed", s.approach_speed);
  t.optional("min_approach_time", s.min_approach_time);
  t.optional("step_pre_hold", s.step_pre_hold);
  t.optional("path_preview", s.path_preview);
  t.optional("path_postview", s.path_postview);
  t.optional("path_max_speed", s.path_max_speed);
  t.optional("path_max_acceleration", s.path_max_acceleration);
  t.optional("raster_turnaround", s.raster_turnaround);
  t.optional("max_command_step", s.max_command_step);
}

/// One axis's gains through the gain table (the single naming of the gains): each key under the axis's
/// namespace, or its fallback (the derived value of `derived`, or the table's fixed default), logged.
PidGains loadAxisGains(const Section& ax, PidGains derived, GainSources* sources) {
  PidGains g = derived;
  const GainTable& table = gainTable();
  for (std::size_t i = 0; i < table.size(); ++i) {
    const GainField& f = table[i];
    const double fallback = f.fallback == GainField::Fallback::kDerived ? f.get(derived) : f.fixed;
    const bool given = ax.has(f.key);
    if (f.kind == GainField::Kind::kAntiWindup) {
      std::string name = antiWindupName(static_cast<AntiWindup>(static_cast<int>(fallback)));
      ax.optional(f.key, name);
      AntiWindup a;
      if (!antiWindupFromName(name, &a)) ax.fail(f.key, "must be back_calculation or conditional_integration");
      f.set(g, static_cast<double>(a));
    } else {
      double v = fallback;
      ax.optional(f.key, v);
      f.set(g, v);
    }
    (*sources)[i] = given                                         ? GainSource::kYaml
                    : f.fallback == GainField::Fallback::kDerived ? GainSource::kDerived
                                                                  : GainSource::kDefault;
  }
  return g;
}

/// The fields a margin refusal of axis `a` names: those of `g` that shape the linear loop and that controller.yaml
/// gives (kp, ki, kd; the derivative filter when kd > 0; a notch's keys when it is on), and the gain design's keys
/// when kp or ki came from the design rule.
std::vector<std::string> marginFields(int a, const PidGains& g, const GainSources& sources) {
  std::vector<std::string> fields;
  bool derived = false;
  const GainTable& table = gainTable();
  for (std::size_t i = 0; i < table.size(); ++i) {
    const std::string key = table[i].key;
    const bool pi = key == "kp" || key == "ki";
    const bool shapes = pi || key == "kd" || (key == "derivative_filter_time" && g.kd > 0.0) ||
                        (key.rfind("notch1/", 0) == 0 && g.notches[0].enabled()) ||
                        (key.rfind("notch2/", 0) == 0 && g.notches[1].enabled());
    if (!shapes) continue;
    std::string field = key;
    std::replace(field.begin(), field.end(), '/', '.');
    if (sources[i] == GainSource::kYaml) fields.push_back(std::string(kAxisNames[a]) + "." + field);
    derived |= pi && sources[i] != GainSource::kYaml;
  }
  if (derived) {
    fields.push_back("gain_design.crossover_frequency");
    fields.push_back("gain_design.phase_margin");
  }
  return fields;
}

void loadLearning(const Section& l, learning::LearningOptions& o, std::string& directory) {
  l.optional("learning_gain", o.learning_gain);
  l.optional("q_bandwidth", o.q_bandwidth);
  l.optional("model_uncertainty", o.model_uncertainty);
  l.optional("max_passes", o.max_passes);
  l.optional("stop_improvement", o.stop_improvement);
  l.optional("patience", o.patience);
  l.optional("rollback_growth", o.rollback_growth);
  l.optional("max_correction", o.max_correction);
  l.optional("pass_pause", o.pass_pause);
  l.optional("directory", directory);
}

/// LearningOptions::validate() with its fields as this struct's paths ("learning.learning_gain"), whether the core
/// names them "learning_gain", "learning/learning_gain" or "learning.learning_gain".
void validateLearning(const learning::LearningOptions& o) {
  try {
    o.validate();
  } catch (const ConfigError& e) {
    std::vector<std::string> fields;
    for (std::string f : e.fields()) {
      for (const char* head : {"learning/", "learning."}) {
        if (f.rfind(head, 0) == 0) f = f.substr(std::string(head).size());
      }
      std::replace(f.begin(), f.end(), '/', '.');
      fields.push_back("learning." + f);
    }
    throw ConfigError(fields, e.rule());
  }
}

/// feedforward/hysteresis_file: a Prandtl-Ishlinskii model per axis (xystage_identify_hysteresis's file), checked
/// against the controller's nominal plants and handed to the builder; feedforward/hysteresis_path: where the loop
/// applies its inverse ("feedforward", the default, or "whole_command"); what it did goes into the notes.
void loadHysteresis(const Section& c, const std::array<xystage_driver::TransferFunction, 2>& plants,
                    ControllerConfig* out) {
  ControllerConfig& config = *out;
  const Section ffs = c.child("feedforward", "feedforward.");
  std::string hysteresis_file, hysteresis_path = "feedforward";
  ffs.optional("hysteresis_file", hysteresis_file);
  ffs.optional("hysteresis_path", hysteresis_path);
  if (hysteresis_path != "feedforward" && hysteresis_path != "whole_command")
    ffs.fail("hysteresis_path", "must be 'feedforward' or 'whole_command', not '" + hysteresis_path + "'");
  config.builder->setHysteresisPath(hysteresis_path == "whole_command" ? HysteresisPath::kWholeCommand
                                                                       : HysteresisPath::kFeedforward);
  if (!hysteresis_file.empty()) {
    if (hysteresis_file.front() != '/') {
      ffs.fail("hysteresis_file",
               "must be an absolute path (in a launch file: $(find xystage_bringup)/config/"
               "hysteresis.yaml), not '" +
                   hysteresis_file + "'");
    }
    std::array<std::optional<hysteresis::HysteresisModel>, 2> models;
    try {
      models = identification::readHysteresisFile(hysteresis_file);
    } catch (const std::invalid_argument& e) {
      ffs.fail("hysteresis_file", e.what());
    }
    for (int a = 0; a < 2; ++a) {
      if (!models[a]) continue;
      // The model maps volts to effective volts of the plant it was fitted against: against another plant's G(0)
      // its output would be scaled by the ratio.
      const double own = std::abs(plants[a].dcGain()), theirs = models[a]->plant_dc_gain;
      if (theirs > 0.0 && std::abs(theirs / own - 1.0) > kHysteresisPlantTolerance) {
        char text[320];
        std::snprintf(text, sizeof text,
                      "%s: the %s model was fitted against a plant of G(0) %.4g m/V, the controller's plant has "
                      "%.4g m/V (%.1f %% apart, more than %.0f %%): identify the hysteresis again with this plant.yaml",
                      hysteresis_file.c_str(), kAxisNames[a], theirs, own, 100.0 * std::abs(theirs / own - 1.0),
                      100.0 * kHysteresisPlantTolerance);
        ffs.fail("hysteresis_file", text);
      }
      if (theirs == 0.0)
        config.notes.push_back(std::string(kAxisNames[a]) + " axis: " + hysteresis_file +
                               " records no plant_dc_gain: not checked against the controller's plant");
      config.builder->setHysteresis(a, *models[a]);
      config.notes.push_back(std::string(kAxisNames[a]) + " axis: hysteresis compensation on (" +
                             std::to_string(models[a]->thresholds.size()) + " plays, from " + hysteresis_file +
                             ", on the " + (hysteresis_path == "whole_command" ? "whole command" : "feedforward") + ")");
    }
  }
}

}  // namespace

LearningSetup learningSetup(const ControllerConfig& config) {
  LearningSetup s;
  s.sample_period = config.sample_period;
  s.plants = config.plants;
  s.gains = config.gains;
  s.options = config.learning;
  s.directory = config.learning_directory;
  const TrajectorySettings& t = config.builder->settings();
  s.output_min = std::max(t.voltage_min[0], t.voltage_min[1]);  // one range for both axes: the narrower
  s.output_max = std::min(t.voltage_max[0], t.voltage_max[1]);
  return s;
}

std::string defaultLearningDirectory() {
  const char* ros_home = std::getenv("ROS_HOME");
  if (ros_home && *ros_home) return std::string(ros_home) + "/xystage/learned";
  const char* home = std::getenv("HOME");
  return std::string(home && *home ? home : ".") + "/.ros/xystage/learned";
}

void ControllerSettings::validate() const {
  xystage_params::require(sample_period > 0.0 && std::isfinite(sample_period), "sample_period", "must be > 0 s");
  nested("trajectory.", [&] { trajectory.validate(); });
  nested("supervisor.", [&] { supervisor.validate(); });
  nested("gain_design.", [&] { gain_design.validate(sample_period); });
  for (int a = 0; a < 2; ++a) nested(std::string(kAxisNames[a]) + ".", [&] { axes[a].validate(sample_period); });
  xystage_params::require(loop_timeout > 0.0 && std::isfinite(loop_timeout), "loop_timeout", "must be > 0 s");
  xystage_params::require(!loop_name.empty(), "loop_name", "must name the driver's sample loop");
  validateLearning(learning);
}

namespace {

/// home/: the position must be one the amplifier reaches without sitting on a rail (DC gain x the voltage range,
/// ends excluded) and inside the travel.
void loadHome(const Section& c, const TrajectorySettings& t, const TrajectoryBuilder& builder, HomeSettings* home) {
  const Section h = c.child("home", "home.");
  if (h.has("position")) h.get("position", home->position);
  h.optional("at_start", home->at_start);
  for (int a = 0; a < 2; ++a) {
    const double gain = builder.inverse(a).dcGain();
    const double low = std::max(std::min(gain * t.voltage_min[a], gain * t.voltage_max[a]), t.travel_min[a]);
    const double high = std::min(std::max(gain * t.voltage_min[a], gain * t.voltage_max[a]), t.travel_max[a]);
    const double p = home->position[a];
    if (!(std::isfinite(p) && p > low && p < high)) {
      char text[300];
      std::snprintf(text, sizeof text,
                    "%s = %.4g um is outside the reachable range %.4g .. %.4g um (DC gain %.4g um/V x %.4g .. "
                    "%.4g V, within the travel %.4g .. %.4g um; the ends are the rails)",
                    a == 0 ? "x" : "y", p * 1e6, low * 1e6, high * 1e6, gain * 1e6, t.voltage_min[a], t.voltage_max[a],
                    t.travel_min[a] * 1e6, t.travel_max[a] * 1e6);
      h.fail("position", text);
    }
  }
}

}  // namespace

ControllerConfig loadControllerConfig(const xystage_params::ParamTree& tree, const std::string& controller) {
  Bindings b;
  ControllerSettings s;

  // nominal_plant/ and stage/: the driver's readers (one reader of each for every package).
  const Section nominal = tree.section("nominal_plant", &b);
  nominal.get("sample_period", s.sample_period);
  for (const char* f : {"trajectory.sample_period", "gain_design.sample_period"}) nominal.bind("sample_period", f);
  const std::array<xystage_driver::TransferFunction, 2> plants =
      xystage_driver::loadNominalPlants(tree.section("nominal_plant", &b, "nominal."));
  const xystage_driver::DeviceLimits stage = xystage_driver::loadStageLimits(tree.section("stage", &b, "stage."));
  const Section st = tree.section("stage", &b);
  s.trajectory.sample_period = s.sample_period;
  s.trajectory.travel_min = stage.travel_min;
  s.trajectory.travel_max = stage.travel_max;
  s.trajectory.voltage_min = stage.voltage_min;
  s.trajectory.voltage_max = stage.voltage_max;
  for (const char* k : {"travel_min", "travel_max", "voltage_min", "voltage_max"})
    st.bind(k, std::string("trajectory.") + k);
  s.gain_design.output_min = std::min(stage.voltage_min[0], stage.voltage_min[1]);
  s.gain_design.output_max = std::max(stage.voltage_max[0], stage.voltage_max[1]);
  st.bind("voltage_min", "gain_design.output_min");
  st.bind("voltage_max", "gain_design.output_max");
  for (int a = 0; a < 2; ++a) {
    s.axes[a].output_min = stage.voltage_min[a];
    s.axes[a].output_max = stage.voltage_max[a];
    st.bind("voltage_min", std::string(kAxisNames[a]) + ".output_min");
    st.bind("voltage_max", std::string(kAxisNames[a]) + ".output_max");
  }

  // controller.yaml.
  const Section c = tree.section(controller, &b);
  const Section t = c.child("trajectory", "trajectory.");
  loadTrajectory(t, s.trajectory);
  t.optional("max_following_error", s.supervisor.max_following_error, "supervisor.max_following_error");
  c.optional("feedback_period", s.supervisor.feedback_period, "supervisor.feedback_period");
  c.optional("loop_timeout", s.loop_timeout);
  c.optional("allow_unstable_gains", s.allow_unstable_gains);
  s.loop_name = tree.fullKey("driver");
  c.optional("loop", s.loop_name, "loop_name");
  s.learning_directory = defaultLearningDirectory();
  loadLearning(c.child("learning", "learning."), s.learning, s.learning_directory);
  if (s.learning_directory.empty()) s.learning_directory = defaultLearningDirectory();  // "" in the file: the default
  const Section d = c.child("gain_design", "gain_design.");
  d.optional("crossover_frequency", s.gain_design.crossover_frequency);
  d.optional("phase_margin", s.gain_design.phase_margin);
  tree.validate(s, b);  // what the gain design needs (the axes still hold valid zero gains)

  // Gains: the design rule on the nominal plant, unless a gain is given explicitly in controller.yaml.
  PidParameterSet derived;
  try {
    derived = defaultGainSet(plants, s.sample_period, s.gain_design);
  } catch (const std::invalid_argument& e) {
    throw tree.explain(
        ConfigError(std::vector<std::string>{"gain_design.crossover_frequency", "gain_design.phase_margin"},
                    std::string("no PI gains on the nominal plant: ") + e.what()),
        b);
  }
  std::array<GainSources, 2> sources{};
  for (int a = 0; a < 2; ++a) {
    PidGains base = derived[a].gains;
    base.output_min = s.axes[a].output_min;
    base.output_max = s.axes[a].output_max;
    s.axes[a] = loadAxisGains(c.child(kAxisNames[a], std::string(kAxisNames[a]) + "."), base, &sources[a]);
  }
  tree.validate(s, b);

  ControllerConfig config;
  config.sample_period = s.sample_period;
  config.loop_name = s.loop_name;
  config.loop_timeout = s.loop_timeout;
  config.allow_unstable_gains = s.allow_unstable_gains;
  config.supervisor = s.supervisor;
  config.plants.assign(plants.begin(), plants.end());
  config.learning = s.learning;
  config.learning_directory = s.learning_directory;
  auto inverseOf = [&](int a) {
    try {
      return InverseModel(plants[a], s.sample_period);
    } catch (const std::invalid_argument& e) {  // zero DC gain: nothing to invert
      nominal.child(kAxisNames[a]).fail("numerator", e.what());
    }
  };
  std::array<InverseModel, 2> inverse{inverseOf(0), inverseOf(1)};
  config.builder = std::make_unique<TrajectoryBuilder>(s.trajectory, std::move(inverse));
  loadHysteresis(c, plants, &config);
  loadHome(c, s.trajectory, *config.builder, &config.home);
  for (int a = 0; a < 2; ++a) {
    // The start-up gains meet the margins a dynamic_reconfigure set must meet: the same rule (acceptGains).
    const GainAcceptance check =
        acceptGains(s.axes[a], config.builder->inverse(a).discretePlant(), s.sample_period, s.allow_unstable_gains);
    config.gains[a] = check.parameters;  // validated above
    const LoopMargins& m = check.margins;
    char margins[160];
    std::snprintf(margins, sizeof(margins), "crossover %.1f Hz, phase margin %.1f deg, gain margin %.1f dB",
                  m.crossover_frequency, m.phase_margin, m.gain_margin);
    config.notes.push_back(std::string(kAxisNames[a]) + " axis: " + describeGains(s.axes[a], &sources[a]) +
                           "; on the nominal plant: " + margins);
    if (check.shortfall.empty()) continue;
    const std::string allow = tree.fullKey(controller + "/allow_unstable_gains");
    if (check.accepted) {
      config.notes.push_back(std::string(kAxisNames[a]) + " axis gains accepted although " + check.shortfall + " (" +
                             allow + " is true)");
      continue;
    }
    const std::string rule = std::string(kAxisNames[a]) + " axis: " + check.shortfall + "; set " + allow +
                             " to true to start with such gains anyway";
    throw tree.explain(ConfigError(marginFields(a, s.axes[a], sources[a]), rule), b);
  }
  return config;
}

TrajectoryRequest homeRequest(const HomeSettings& home) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kStep);
  r.axes = kAxisMaskX | kAxisMaskY;
  r.mode = static_cast<int>(ControllerMode::kFeedback);
  r.target = {home.position[0], home.position[1]};
  return r;
}

ControllerConfig loadControllerConfig(const ros::NodeHandle& nh, const std::string& name) {
  return loadControllerConfig(xystage_params::fetchParamTree(nh, name), xystage_params::relativeName(nh, name));
}

}  // namespace xystage_control
