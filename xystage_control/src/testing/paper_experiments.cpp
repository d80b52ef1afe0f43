#include "xystage_control/testing/paper_experiments.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#ifndef XYSTAGE_EXPERIMENTS_FILE
#error "XYSTAGE_EXPERIMENTS_FILE (the path of config/experiments.yaml) is set by xystage_control/CMakeLists.txt"
#endif

namespace xystage_control {

namespace {

// The names the table uses, as experiments.py (goals.py) spells them.
const std::map<std::string, int> kTypes{{"step", 0}, {"staircase", 1}, {"sine", 2}, {"triangle", 3}, {"circle", 4}};
const std::map<std::string, int> kAxes{{"x", kAxisMaskX}, {"y", kAxisMaskY}, {"xy", kAxisMaskX | kAxisMaskY}};
const std::map<std::string, int> kModes{
    {"fb", 1}, {"feedback", 1}, {"ff+fb", 2}, {"fffb", 2}, {"feedforward_feedback", 2}, {"ff", 3}, {"feedforward", 3}};
const std::set<std::string> kReports{"setup", "resolution", "step",   "repeatability",
                                     "sine",  "triangle",   "circle", "cross_coupling", "hysteresis"};
const std::map<std::string, int> kLearningModes{{"zero", 0}, {"continue", 1}, {"play", 2}};
const std::set<std::string> kEntryKeys{"label", "reproduces", "report", "goal", "fallbacks", "round_trips"};

struct Context {
  const std::string& path;
  std::string where;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::invalid_argument(path + ": " + where + (key.empty() ? "" : "." + key) + ": " + what);
  }
};

bool isString(const YAML::Node& n) {
  return n.IsScalar() && n.Tag() == "!";
}

double number(const YAML::Node& n, const Context& c, const std::string& key) {
  double v = 0.0;
  if (!n.IsScalar() || isString(n) || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
    c.fail(key, "'" + (n.IsScalar() ? n.Scalar() : std::string("(not a scalar)")) + "' must be a number (SI units)");
  return v;
}

std::int64_t integer(const YAML::Node& n, const Context& c, const std::string& key) {
  std::int64_t v = 0;
  if (!n.IsScalar() || isString(n) || !YAML::convert<std::int64_t>::decode(n, v))
    c.fail(key, "'" + (n.IsScalar() ? n.Scalar() : std::string("(not a scalar)")) + "' must be an integer");
  return v;
}

int named(const YAML::Node& n, const std::map<std::string, int>& names, const Context& c, const std::string& key) {
  std::string s = n.IsScalar() ? n.Scalar() : "";
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return std::tolower(ch); });
  const auto it = names.find(s);
  if (it == names.end()) {
    std::string known;
    for (const auto& [name, value] : names) known += (known.empty() ? "" : ", ") + name;
    c.fail(key, "'" + s + "' must be one of " + known);
  }
  return it->second;
}

// Sets every field `goal` names on `r` (the learning fields on `l`); unknown fields are refused, naming them.
void applyGoalFields(const YAML::Node& goal, const Context& c, TrajectoryRequest& r, LearningFields& l) {
  if (!goal.IsMap()) c.fail("", "must be a mapping of goal fields");
  for (const auto& item : goal) {
    const std::string key = item.first.as<std::string>();
    const YAML::Node& v = item.second;
    if (key == "type")
      r.type = named(v, kTypes, c, key);
    else if (key == "axes")
      r.axes = named(v, kAxes, c, key);
    else if (key == "mode")
      r.mode = named(v, kModes, c, key);
    else if (key == "target" || key == "offset") {
      if (!v.IsSequence() || v.size() != 2) c.fail(key, "must be a list [x, y] in m");
      AxisArray& pair = key == "target" ? r.target : r.offset;
      pair = {number(v[0], c, key), number(v[1], c, key)};
    } else if (key == "step_height")
      r.step_height = number(v, c, key);
    else if (key == "step_dwell")
      r.step_dwell = number(v, c, key);
    else if (key == "duration")
      r.duration = number(v, c, key);
    else if (key == "amplitude")
      r.amplitude = number(v, c, key);
    else if (key == "frequency")
      r.frequency = number(v, c, key);
    else if (key == "speed")
      r.speed = number(v, c, key);
    else if (key == "approach_time")
      r.approach_time = number(v, c, key);
    else if (key == "step_count")
      r.step_count = integer(v, c, key);
    else if (key == "direction")
      r.direction = static_cast<int>(integer(v, c, key));
    else if (key == "cycles")
      r.cycles = integer(v, c, key);
    else if (key == "settling_cycles")
      r.settling_cycles = integer(v, c, key);
    else if (key == "harmonics")
      r.harmonics = integer(v, c, key);
    else if (key == "learning_passes") {
      l.passes = integer(v, c, key);
      if (l.passes < 0) c.fail(key, "must be >= 0");
    } else if (key == "learning_mode")
      l.mode = named(v, kLearningModes, c, key);
    else if (key == "learning_gain")
      l.gain = number(v, c, key);
    else if (key == "save_learned") {
      bool flag = false;
      if (!v.IsScalar() || !YAML::convert<bool>::decode(v, flag)) c.fail(key, "must be true or false");
      l.save = flag;
    } else
      c.fail(key, "unknown goal field (see xystage_msgs/action/Trajectory.action)");
  }
}

bool validLabel(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(),
                                   [](unsigned char ch) { return std::islower(ch) || std::isdigit(ch) || ch == '_'; });
}

Experiment parseEntry(const YAML::Node& item, std::size_t n, const std::string& path) {
  Context c{path, "experiments[" + std::to_string(n) + "]"};
  if (!item.IsMap()) c.fail("", "must be a mapping");
  for (const auto& key : item)
    if (!kEntryKeys.count(key.first.as<std::string>())) c.fail(key.first.as<std::string>(), "unknown key");
  Experiment e;
  e.label = item["label"] && item["label"].IsScalar() ? item["label"].Scalar() : "";
  if (!validLabel(e.label)) c.fail("label", "'" + e.label + "' must be [a-z0-9_]+");
  c.where += " (" + e.label + ")";
  e.reproduces = item["reproduces"] && item["reproduces"].IsScalar() ? item["reproduces"].Scalar() : "";
  e.report = item["report"] && item["report"].IsScalar() ? item["report"].Scalar() : "";
  if (!kReports.count(e.report)) c.fail("report", "'" + e.report + "' is not one the report knows");
  const YAML::Node goal = item["goal"];
  for (const char* required : {"type", "axes", "mode"})
    if (!goal || !goal.IsMap() || !goal[required]) c.fail(std::string("goal.") + required, "is missing");
  Context goal_context{path, c.where + ".goal"};
  applyGoalFields(goal, goal_context, e.request, e.learning);
  if (const YAML::Node fallbacks = item["fallbacks"]) {
    if (!fallbacks.IsSequence()) c.fail("fallbacks", "must be a list of goal fields");
    for (std::size_t k = 0; k < fallbacks.size(); ++k) {
      TrajectoryRequest f = e.request;
      LearningFields unused = e.learning;
      applyGoalFields(fallbacks[k], Context{path, c.where + ".fallbacks[" + std::to_string(k) + "]"}, f, unused);
      e.fallbacks.push_back(f);
    }
  }
  if (const YAML::Node trips = item["round_trips"]) {
    e.round_trips = integer(trips, c, "round_trips");
    if (e.round_trips < 0) c.fail("round_trips", "must be >= 0");
    if (e.round_trips > 0 && e.request.type != static_cast<int>(Shape::kStaircase))
      c.fail("round_trips", "needs a staircase goal");
  }
  return e;
}

}  // namespace

ExperimentTable ExperimentTable::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot read the experiments table");
  std::stringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

ExperimentTable ExperimentTable::parse(const std::string& yaml, const std::string& path) {
  YAML::Node document;
  try {
    document = YAML::Load(yaml);
  } catch (const YAML::Exception& error) {
    throw std::invalid_argument(path + ": not YAML: " + error.what());
  }
  const YAML::Node list = document.IsMap() ? document["experiments"] : YAML::Node();
  if (!list || !list.IsSequence()) throw std::invalid_argument(path + ": needs a list 'experiments'");
  ExperimentTable table;
  table.path_ = path;
  std::set<std::string> seen;
  for (std::size_t n = 0; n < list.size(); ++n) {
    Experiment e = parseEntry(list[n], n, path);
    if (!seen.insert(e.label).second)
      throw std::invalid_argument(path + ": experiments[" + std::to_string(n) + "].label: '" + e.label +
                                  "' appears twice");
    table.experiments_.push_back(std::move(e));
  }
  return table;
}

const Experiment& ExperimentTable::at(const std::string& label) const {
  for (const Experiment& e : experiments_)
    if (e.label == label) return e;
  throw std::invalid_argument(path_ + ": no experiment labelled '" + label + "'");
}

std::string defaultExperimentsFile() {
  return XYSTAGE_EXPERIMENTS_FILE;
}

std::string formatLearning(const LearningFields& l) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, "learning_passes=%lld learning_mode=%d save_learned=%d learning_gain=%.17g",
                static_cast<long long>(l.passes), l.mode, l.save ? 1 : 0, l.gain);
  return buffer;
}

std::string formatRequest(const TrajectoryRequest& r) {
  char buffer[1024];
  std::snprintf(buffer, sizeof buffer,
                "type=%d axes=%d mode=%d target=%.17g,%.17g step_height=%.17g step_count=%lld step_dwell=%.17g "
                "duration=%.17g offset=%.17g,%.17g amplitude=%.17g frequency=%.17g speed=%.17g direction=%d "
                "cycles=%lld settling_cycles=%lld harmonics=%lld approach_time=%.17g",
                r.type, r.axes, r.mode, r.target[0], r.target[1], r.step_height, static_cast<long long>(r.step_count),
                r.step_dwell, r.duration, r.offset[0], r.offset[1], r.amplitude, r.frequency, r.speed, r.direction,
                static_cast<long long>(r.cycles), static_cast<long long>(r.settling_cycles),
                static_cast<long long>(r.harmonics), r.approach_time);
  return buffer;
}

AxisArray peakToPeak(const std::vector<xystage_driver::Sample>& samples, std::size_t first) {
  if (first >= samples.size()) throw std::invalid_argument("peakToPeak: no samples after the first one asked for");
  AxisArray lo = samples[first].position, hi = lo;
  for (std::size_t k = first + 1; k < samples.size(); ++k) {
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], samples[k].position[a]);
      hi[a] = std::max(hi[a], samples[k].position[a]);
    }
  }
  return {hi[0] - lo[0], hi[1] - lo[1]};
}

std::vector<LevelStatistics> staircaseLevels(const std::vector<xystage_driver::Sample>& samples, std::size_t first,
                                             std::size_t dwell, std::size_t levels) {
  if (dwell < 2) throw std::invalid_argument("staircaseLevels: dwell must be at least 2 samples");
  if (samples.size() < first + levels * dwell)
    throw std::invalid_argument("staircaseLevels: the samples end before the last level's dwell");
  std::vector<LevelStatistics> out(levels);
  const double n = dwell - dwell / 2;  // samples in the last half
  for (std::size_t level = 0; level < levels; ++level) {
    double sum = 0.0, sq = 0.0;
    for (std::size_t k = first + level * dwell + dwell / 2; k < first + (level + 1) * dwell; ++k) {
      sum += samples[k].position[0];
      sq += samples[k].position[0] * samples[k].position[0];
    }
    out[level].mean = sum / n;
    out[level].std_dev = std::sqrt(std::max(0.0, sq / n - out[level].mean * out[level].mean));
  }
  return out;
}

}  // namespace xystage_control
