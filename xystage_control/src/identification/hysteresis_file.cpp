// hysteresis.yaml: writing the fitted models and reading them back (the controller's feedforward/hysteresis_file).
// Every refusal names the file and the key. hysteresis_fit.h.
#include <array>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_params/config_error.h"

namespace xystage_control::identification {

using hysteresis::HysteresisModel;

namespace {

const char* const kAxisName[2] = {"x", "y"};

[[noreturn]] void fail(const std::string& file, const std::string& key, const std::string& why) {
  throw std::invalid_argument(file + ": " + key + ": " + why);
}

std::vector<double> numbers(const YAML::Node& axis, const std::string& key, const std::string& file,
                            const std::string& path) {
  const YAML::Node n = axis[key];
  if (!n) fail(file, path + key, "missing");
  if (!n.IsSequence()) fail(file, path + key, "must be a list of numbers");
  std::vector<double> v;
  for (std::size_t i = 0; i < n.size(); ++i) {
    try {
      v.push_back(n[i].as<double>());
    } catch (const YAML::Exception&) {
      fail(file, path + key + "[" + std::to_string(i) + "]", "not a number: '" + YAML::Dump(n[i]) + "'");
    }
  }
  return v;
}

double number(const YAML::Node& axis, const std::string& key, const std::string& file, const std::string& path) {
  const YAML::Node n = axis[key];
  if (!n) fail(file, path + key, "missing");
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    fail(file, path + key, "not a number: '" + YAML::Dump(n) + "'");
  }
}

}  // namespace

std::string hysteresisYaml(const std::array<std::optional<HysteresisFit>, 2>& fits,
                           const std::array<std::string, 2>& sources) {
  std::string s =
      "# Prandtl-Ishlinskii hysteresis of the stage (xystage_identify_hysteresis; xystage_control/README.md,\n"
      "# \"Hysteresis compensation\"): effective voltage v = position / G(0) of plant.yaml against the input u,\n"
      "#   v = gain u + sum_i weights[i] play_{thresholds[i]}(u) + offset   (V),\n"
      "# fitted (unless a source says otherwise) by output error through plant.yaml's dynamics. Enable it with the\n"
      "# controller's feedforward/hysteresis_file.\n"
      "hysteresis:\n";
  char line[256];
  for (int a = 0; a < 2; ++a) {
    if (!fits[a]) continue;
    const HysteresisModel& m = fits[a]->model;
    s += std::string("  ") + kAxisName[a] + ":\n";
    std::snprintf(line, sizeof(line),
                  "    gain: %.12g          # a0, effective V per V\n    offset: %.12g        # V\n"
                  "    input_min: %.12g     # V\n    input_max: %.12g     # V\n",
                  m.gain, m.offset, m.input_min, m.input_max);
    s += line;
    for (const auto& [key, values] : {std::pair<const char*, const std::vector<double>*>{"thresholds", &m.thresholds},
                                      std::pair<const char*, const std::vector<double>*>{"weights", &m.weights}}) {
      s += std::string("    ") + key + ": [";
      for (std::size_t i = 0; i < values->size(); ++i) {
        std::snprintf(line, sizeof(line), "%s%.12g", i ? ", " : "", (*values)[i]);
        s += line;
      }
      s += std::string("]") + (std::string(key) == "thresholds" ? "   # V" : "   # effective V per V") + "\n";
    }
    if (m.plant_dc_gain > 0.0) {
      std::snprintf(
          line, sizeof(line),
          "    plant_dc_gain: %.12g   # m/V, G(0) of the plant fitted against (the controller checks its own)\n",
          m.plant_dc_gain);
      s += line;
    }
    if (fits[a]->rows > 0) {  // a model re-written without its fit (a Hammerstein pairing) has no residual
      std::snprintf(line, sizeof(line), "    rms_residual: %.6g   # V\n", fits[a]->rms_residual);
      s += line;
    }
    if (!sources[a].empty()) s += "    source: \"" + sources[a] + "\"\n";
  }
  return s;
}

std::array<std::optional<HysteresisModel>, 2> readHysteresisFile(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(path + ": cannot be read as YAML: " + e.what());
  }
  const YAML::Node h = root.IsMap() ? root["hysteresis"] : YAML::Node();
  if (!h || !h.IsMap()) fail(path, "hysteresis", "missing or not a map (of x and/or y)");
  std::array<std::optional<HysteresisModel>, 2> models;
  for (int a = 0; a < 2; ++a) {
    const YAML::Node axis = h[kAxisName[a]];
    if (!axis) continue;
    const std::string key = std::string("hysteresis/") + kAxisName[a] + "/";
    if (!axis.IsMap()) fail(path, key.substr(0, key.size() - 1), "must be a map");
    HysteresisModel m;
    m.gain = number(axis, "gain", path, key);
    m.offset = number(axis, "offset", path, key);
    m.input_min = number(axis, "input_min", path, key);
    m.input_max = number(axis, "input_max", path, key);
    m.thresholds = numbers(axis, "thresholds", path, key);
    m.weights = numbers(axis, "weights", path, key);
    if (axis["plant_dc_gain"]) m.plant_dc_gain = number(axis, "plant_dc_gain", path, key);
    try {
      m.validate();
    } catch (const xystage_params::ConfigError& e) {
      std::string keys;
      for (const std::string& f : e.fields()) keys += (keys.empty() ? "" : ", ") + key + f;
      fail(path, keys, e.rule());
    }
    models[a] = std::move(m);
  }
  if (!models[0] && !models[1]) fail(path, "hysteresis", "names neither x nor y");
  return models;
}

}  // namespace xystage_control::identification
