#include "controller_config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <type_traits>

#include <boost/any.hpp>

#include "xystage_control/gain_table.h"
#include "xystage_control/loop_design.h"
#include "xystage_control/simulated_session.h"  // defaultGainSet, GainDesign

namespace xystage_control {
namespace {

const char* const kAxisNames[2] = {"x", "y"};

/// A required parameter: missing or of the wrong type is an error naming the full parameter name.
template <class T>
T required(const ros::NodeHandle& nh, const std::string& name) {
  T value;
  if (!nh.getParam(name, value)) {
    throw std::runtime_error("missing or malformed required parameter " + nh.resolveName(name));
  }
  return value;
}

/// An optional parameter: its default when absent. Present but of the wrong type (a string for a gain, 5.0
/// for a count) is an error naming the parameter, never a silent fall-back to the default.
template <class T>
T optional(const ros::NodeHandle& nh, const std::string& name, const T& fallback, bool* given = nullptr) {
  T value;
  const bool found = nh.getParam(name, value);
  if (given != nullptr) *given = found;
  if (!found && nh.hasParam(name)) {
    throw std::runtime_error("parameter " + nh.resolveName(name) + " has the wrong type (expected " +
                             (std::is_same<T, std::string>::value ? "a string"
                              : std::is_same<T, int>::value   ? "an integer"
                                                              : "a number") + ")");
  }
  if (!found) value = fallback;
  return value;
}

/// A list of numbers. YAML 1.1 (PyYAML, rosparam) reads an exponent without a sign, such as 3.206e4 in
/// config/plant.yaml, as a string; such entries are accepted when the whole string is a number.
std::vector<double> numberList(const ros::NodeHandle& nh, const std::string& name) {
  XmlRpc::XmlRpcValue list;
  if (!nh.getParam(name, list)) throw std::runtime_error("missing required parameter " + nh.resolveName(name));
  if (list.getType() != XmlRpc::XmlRpcValue::TypeArray) {
    throw std::runtime_error("parameter " + nh.resolveName(name) + " must be a list of numbers");
  }
  std::vector<double> values;
  for (int i = 0; i < list.size(); ++i) {
    XmlRpc::XmlRpcValue& v = list[i];
    switch (v.getType()) {
      case XmlRpc::XmlRpcValue::TypeDouble: values.push_back(static_cast<double>(v)); break;
      case XmlRpc::XmlRpcValue::TypeInt: values.push_back(static_cast<int>(v)); break;
      case XmlRpc::XmlRpcValue::TypeString: {
        const std::string text = static_cast<std::string>(v);
        std::size_t used = 0;
        double number = 0.0;
        try {
          number = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size()) {
          throw std::runtime_error("parameter " + nh.resolveName(name) + "[" + std::to_string(i) + "] is not a number: '" + text + "'");
        }
        values.push_back(number);
        break;
      }
      default:
        throw std::runtime_error("parameter " + nh.resolveName(name) + "[" + std::to_string(i) + "] is not a number");
    }
  }
  return values;
}

AxisArray axisPair(const ros::NodeHandle& nh, const std::string& name) {
  const std::vector<double> v = numberList(nh, name);
  if (v.size() != 2 || !std::isfinite(v[0]) || !std::isfinite(v[1])) {
    throw std::runtime_error("parameter " + nh.resolveName(name) + " must be a list of two finite numbers [x, y]");
  }
  return {v[0], v[1]};
}

xystage_driver::TransferFunction plantFromParameters(const ros::NodeHandle& nh, const std::string& axis) {
  const std::string base = "nominal_plant/" + axis;
  try {
    return xystage_driver::TransferFunction(numberList(nh, base + "/numerator"), numberList(nh, base + "/denominator"));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("parameter " + nh.resolveName(base) + ": " + e.what());
  }
}

TrajectorySettings trajectorySettings(const ros::NodeHandle& nh, const ros::NodeHandle& t, double ts) {
  TrajectorySettings s;
  s.sample_period = ts;
  s.travel_min = axisPair(nh, "stage/travel_min");
  s.travel_max = axisPair(nh, "stage/travel_max");
  s.voltage_min = axisPair(nh, "stage/voltage_min");
  s.voltage_max = axisPair(nh, "stage/voltage_max");
  s.voltage_headroom = optional(t, "voltage_headroom", s.voltage_headroom);
  s.max_frequency = optional(t, "max_frequency", s.max_frequency);
  s.max_harmonic_frequency = optional(t, "max_harmonic_frequency", s.max_harmonic_frequency);
  s.max_duration = optional(t, "max_duration", s.max_duration);
  s.default_step_duration = optional(t, "default_step_duration", s.default_step_duration);
  s.default_cycles = optional(t, "default_cycles", static_cast<int>(s.default_cycles));
  s.default_settling_cycles = optional(t, "default_settling_cycles", static_cast<int>(s.default_settling_cycles));
  s.min_settling_time = optional(t, "min_settling_time", s.min_settling_time);
  s.default_harmonics = optional(t, "default_harmonics", static_cast<int>(s.default_harmonics));
  s.approach_speed = optional(t, "approach_speed", s.approach_speed);
  s.min_approach_time = optional(t, "min_approach_time", s.min_approach_time);
  s.step_pre_hold = optional(t, "step_pre_hold", s.step_pre_hold);
  return s;
}

/// One axis's gains through the gain table: each key under `ax`, or its fallback (the derived value of
/// `derived`, or the table's fixed default).
PidGains axisGains(const ros::NodeHandle& ax, PidGains derived, GainSources* sources) {
  PidGains g = derived;
  const GainTable& table = gainTable();
  for (std::size_t i = 0; i < table.size(); ++i) {
    const GainField& f = table[i];
    const double fallback = f.fallback == GainField::Fallback::kDerived ? f.get(derived) : f.fixed;
    bool given = false;
    if (f.kind == GainField::Kind::kAntiWindup) {
      const std::string name = optional<std::string>(ax, f.key, antiWindupName(static_cast<AntiWindup>(static_cast<int>(fallback))), &given);
      AntiWindup a;
      if (!antiWindupFromName(name, &a)) {
        throw std::runtime_error("parameter " + ax.resolveName(f.key) +
                                 " must be back_calculation or conditional_integration, got '" + name + "'");
      }
      f.set(g, static_cast<double>(a));
    } else {
      f.set(g, optional(ax, f.key, fallback, &given));
    }
    (*sources)[i] = given ? GainSource::kYaml
                    : f.fallback == GainField::Fallback::kDerived ? GainSource::kDerived
                                                                  : GainSource::kDefault;
  }
  return g;
}

}  // namespace

ControllerConfig loadControllerConfig(const ros::NodeHandle& nh, const ros::NodeHandle& pnh) {
  ControllerConfig c;
  const double ts = c.sample_period = required<double>(nh, "nominal_plant/sample_period");
  if (!(ts > 0.0)) throw std::runtime_error("parameter " + nh.resolveName("nominal_plant/sample_period") + " must be > 0 s");
  const std::array<xystage_driver::TransferFunction, 2> nominal{plantFromParameters(nh, "x"), plantFromParameters(nh, "y")};

  const ros::NodeHandle t(pnh, "trajectory");
  const TrajectorySettings s = trajectorySettings(nh, t, ts);
  try {
    c.builder = std::make_unique<TrajectoryBuilder>(
        s, std::array<InverseModel, 2>{InverseModel(nominal[0], ts), InverseModel(nominal[1], ts)});
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("parameters under ") + t.getNamespace() + ": " + e.what());
  }
  c.supervisor.max_following_error = optional(t, "max_following_error", 5.0e-6);
  if (!(c.supervisor.max_following_error >= 0.0) || !std::isfinite(c.supervisor.max_following_error)) {
    throw std::runtime_error("parameter " + t.resolveName("max_following_error") + " must be >= 0 m (0 = off)");
  }
  c.supervisor.feedback_period = optional(pnh, "feedback_period", 0.1);
  if (!(c.supervisor.feedback_period > 0.0) || c.supervisor.feedback_period > 10.0) {
    throw std::runtime_error("parameter " + pnh.resolveName("feedback_period") + " must be in (0, 10] s");
  }
  c.loop_timeout = optional(pnh, "loop_timeout", 10.0);
  c.loop_name = optional<std::string>(pnh, "loop", nh.resolveName("driver"));

  // Gains: the design rule on the nominal plant, unless a gain is given explicitly in controller.yaml.
  GainDesign design;
  const ros::NodeHandle d(pnh, "gain_design");
  design.crossover_frequency = optional(d, "crossover_frequency", design.crossover_frequency);
  design.phase_margin = optional(d, "phase_margin", design.phase_margin);
  if (!(design.crossover_frequency > 0.0) || !(design.crossover_frequency < 0.5 / ts)) {
    throw std::runtime_error("parameter " + d.resolveName("crossover_frequency") + " must be in (0, " +
                             std::to_string(0.5 / ts) + ") Hz, below the loop's Nyquist frequency");
  }
  if (!(design.phase_margin > 0.0) || !(design.phase_margin < 90.0)) {
    throw std::runtime_error("parameter " + d.resolveName("phase_margin") + " must be in (0, 90) deg (a PI has less than 90)");
  }
  design.output_min = std::min(s.voltage_min[0], s.voltage_min[1]);
  design.output_max = std::max(s.voltage_max[0], s.voltage_max[1]);
  PidParameterSet derived;
  try {
    derived = defaultGainSet(nominal, ts, design);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("parameters under ") + d.getNamespace() + ": " + e.what());
  }
  for (int a = 0; a < 2; ++a) {
    const ros::NodeHandle ax(pnh, kAxisNames[a]);
    PidGains base = derived[a].gains;
    base.output_min = s.voltage_min[a];
    base.output_max = s.voltage_max[a];
    GainSources sources{};
    const PidGains g = axisGains(ax, base, &sources);
    try {
      c.gains[a] = PidParameters::make(g, ts);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("parameters under " + ax.getNamespace() + ": " + e.what());
    }
    const LoopMargins m = computeMargins(c.gains[a], c.builder->inverse(a).discretePlant(), ts);
    char margins[160];
    std::snprintf(margins, sizeof(margins), "crossover %.1f Hz, phase margin %.1f deg, gain margin %.1f dB",
                  m.crossover_frequency, m.phase_margin, m.gain_margin);
    c.notes.push_back(std::string(kAxisNames[a]) + " axis: " + describeGains(g, &sources) + "; on the nominal plant: " + margins);
  }
  return c;
}

void seedReconfigure(const ros::NodeHandle& pnh, const PidParameterSet& gains) {
  for (int a = 0; a < 2; ++a) {
    for (const GainField& f : gainTable()) {
      const std::string name = reconfigureName(kAxisNames[a], f);
      const double v = f.get(gains[a].gains);
      if (f.kind == GainField::Kind::kAntiWindup) {
        pnh.setParam(name, static_cast<int>(v));
      } else {
        pnh.setParam(name, v);
      }
    }
  }
}

PidGains gainsFromReconfigure(const GainsConfig& config, int axis, PidGains base) {
  // The generated config's own description of its parameters: name -> value.
  std::map<std::string, double> values;
  for (const GainsConfig::AbstractParamDescriptionConstPtr& p : GainsConfig::__getParamDescriptions__()) {
    boost::any v;
    p->getValue(config, v);
    if (const double* d = boost::any_cast<double>(&v)) values[p->name] = *d;
    if (const int* i = boost::any_cast<int>(&v)) values[p->name] = *i;
  }
  for (const GainField& f : gainTable()) {
    const std::string name = reconfigureName(kAxisNames[axis], f);
    const auto it = values.find(name);
    if (it == values.end()) throw std::invalid_argument("cfg/Gains.cfg has no numeric parameter " + name);
    f.set(base, it->second);
  }
  return base;
}

}  // namespace xystage_control
