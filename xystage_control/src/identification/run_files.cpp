#include "xystage_control/identification/run_files.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "xystage_params/config_error.h"

namespace xystage_control::identification {

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& key, const std::string& why) {
  throw std::invalid_argument(file + ": " + key + ": " + why);
}

template <class T>
T scalar(const YAML::Node& map, const std::string& key, const std::string& file, const std::string& path) {
  const YAML::Node n = map[key];
  if (!n) fail(file, path + key, "missing");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    fail(file, path + key, "not a " + std::string(std::is_same<T, std::string>::value ? "string" : "number") +
                               ": '" + YAML::Dump(n) + "'");
  }
}

template <class T>
void optional(const YAML::Node& map, const std::string& key, T& value, const std::string& file, const std::string& path) {
  if (map[key]) value = scalar<T>(map, key, file, path);
}

std::string csvPathOf(const std::string& yaml_path) {
  const std::size_t dot = yaml_path.rfind('.');
  const std::size_t slash = yaml_path.rfind('/');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? yaml_path.substr(0, dot) : yaml_path) + ".csv";
}

void readCsv(const std::string& path, RunRecord& run) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot be read (the run's samples, beside its YAML)");
  std::string line;
  if (!std::getline(in, line)) throw std::invalid_argument(path + ": empty");
  std::vector<std::string> names;
  {
    std::stringstream s(line);
    std::string c;
    while (std::getline(s, c, ',')) {
      while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
      names.push_back(c);
    }
  }
  const std::vector<std::string> required{"index", "u_x", "u_y", "y_x", "y_y"};
  for (std::size_t i = 0; i < required.size(); ++i)
    if (i >= names.size() || names[i] != required[i])
      throw std::invalid_argument(path + ": header must begin with index,u_x,u_y,y_x,y_y (got '" + line + "')");
  const bool has_r = names.size() >= 7 && names[5] == "r_x" && names[6] == "r_y";
  if (run.closed_loop && !has_r)
    throw std::invalid_argument(path + ": a closed-loop run needs the columns r_x,r_y after y_y");
  const std::size_t columns = has_r ? 7 : 5;
  long long expected_index = 0;
  std::size_t line_number = 1;
  std::vector<double> v(columns);
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line == "\r") continue;
    const char* p = line.c_str();
    for (std::size_t c = 0; c < columns; ++c) {
      char* end = nullptr;
      v[c] = std::strtod(p, &end);
      if (end == p || !std::isfinite(v[c]))
        throw std::invalid_argument(path + ":" + std::to_string(line_number) + ": column " + names[c] +
                                    " is not a finite number");
      p = end;
      if (c + 1 < columns) {
        if (*p != ',') throw std::invalid_argument(path + ":" + std::to_string(line_number) + ": fewer than " +
                                                   std::to_string(columns) + " columns");
        ++p;
      }
    }
    const auto index = static_cast<long long>(std::llround(v[0]));
    if (line_number == 2) expected_index = index;
    if (index != expected_index)
      throw std::invalid_argument(path + ":" + std::to_string(line_number) + ": index " + std::to_string(index) +
                                  " where " + std::to_string(expected_index) +
                                  " was expected (samples must be contiguous: a lost sample spoils the estimate)");
    ++expected_index;
    run.u[0].push_back(v[1]);
    run.u[1].push_back(v[2]);
    run.y[0].push_back(v[3]);
    run.y[1].push_back(v[4]);
    if (has_r) {
      run.r[0].push_back(v[5]);
      run.r[1].push_back(v[6]);
    }
  }
  if (run.u[0].empty()) throw std::invalid_argument(path + ": no samples");
}

}  // namespace

RunRecord readRunFiles(const std::string& yaml_path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(yaml_path + ": cannot be read as YAML: " + e.what());
  }
  if (!root.IsMap()) throw std::invalid_argument(yaml_path + ": not a map of keys");
  RunRecord run;
  run.name = yaml_path;
  const std::string axis = scalar<std::string>(root, "excited_axis", yaml_path, "");
  if (axis != "x" && axis != "y") fail(yaml_path, "excited_axis", "must be x or y, not '" + axis + "'");
  run.excited_axis = axis == "x" ? 0 : 1;
  const std::string loop = scalar<std::string>(root, "loop", yaml_path, "");
  if (loop != "open" && loop != "closed") fail(yaml_path, "loop", "must be open or closed, not '" + loop + "'");
  run.closed_loop = loop == "closed";
  run.amplitude = scalar<double>(root, "amplitude", yaml_path, "");
  if (root["bias"]) {
    const YAML::Node b = root["bias"];
    if (!b.IsSequence() || b.size() != 2) fail(yaml_path, "bias", "must be [V, V]");
    for (int a = 0; a < 2; ++a) run.bias[a] = b[a].as<double>();
  } else if (!run.closed_loop) {
    fail(yaml_path, "bias", "missing (an open-loop run states the voltages it excited around)");
  }
  const YAML::Node e = root["excitation"];
  if (!e || !e.IsMap()) fail(yaml_path, "excitation", "missing or not a map");
  ExcitationSpec& s = run.excitation;
  const std::string kind = scalar<std::string>(e, "kind", yaml_path, "excitation/");
  if (!excitationKindFromName(kind, &s.kind))
    fail(yaml_path, "excitation/kind", "must be square, swept_sine, multisine, prbs or triangle, not '" + kind + "'");
  s.sample_period = scalar<double>(e, "sample_period", yaml_path, "excitation/");
  s.amplitude = scalar<double>(e, "amplitude", yaml_path, "excitation/");
  s.f_min = scalar<double>(e, "f_min", yaml_path, "excitation/");
  s.f_max = scalar<double>(e, "f_max", yaml_path, "excitation/");
  s.period = scalar<double>(e, "period", yaml_path, "excitation/");
  s.periods = scalar<int>(e, "periods", yaml_path, "excitation/");
  s.transient_periods = scalar<int>(e, "transient_periods", yaml_path, "excitation/");
  s.crest_factor = scalar<double>(e, "crest_factor", yaml_path, "excitation/");
  s.seed = scalar<std::uint32_t>(e, "seed", yaml_path, "excitation/");
  optional(e, "lines_per_decade", s.lines_per_decade, yaml_path, "excitation/");
  optional(e, "prbs_clock", s.prbs_clock, yaml_path, "excitation/");
  try {
    s.validate();
  } catch (const xystage_params::ConfigError& err) {
    std::string keys;
    for (const std::string& f : err.fields()) keys += (keys.empty() ? "excitation/" : ", excitation/") + f;
    fail(yaml_path, keys, err.rule());
  }
  readCsv(csvPathOf(yaml_path), run);
  return run;
}

void writeRunFiles(const RunRecord& run, const std::string& stem) {
  std::ofstream y(stem + ".yaml");
  const ExcitationSpec& s = run.excitation;
  char text[1024];
  std::snprintf(text, sizeof(text),
                "excited_axis: %s\nloop: %s\namplitude: %.17g\nbias: [%.17g, %.17g]\nexcitation:\n  kind: %s\n"
                "  sample_period: %.17g\n  amplitude: %.17g\n  f_min: %.17g\n  f_max: %.17g\n  period: %.17g\n"
                "  periods: %d\n  transient_periods: %d\n  crest_factor: %.17g\n  seed: %u\n  lines_per_decade: %d\n"
                "  prbs_clock: %.17g\n",
                run.excited_axis == 0 ? "x" : "y", run.closed_loop ? "closed" : "open", run.amplitude, run.bias[0],
                run.bias[1], excitationKindName(s.kind), s.sample_period, s.amplitude, s.f_min, s.f_max, s.period,
                s.periods, s.transient_periods, s.crest_factor, s.seed, s.lines_per_decade, s.prbs_clock);
  y << text;
  if (!y) throw std::runtime_error(stem + ".yaml: cannot be written");
  std::FILE* c = std::fopen((stem + ".csv").c_str(), "w");
  if (!c) throw std::runtime_error(stem + ".csv: cannot be written");
  std::fputs(run.closed_loop ? "index,u_x,u_y,y_x,y_y,r_x,r_y\n" : "index,u_x,u_y,y_x,y_y\n", c);
  for (std::size_t k = 0; k < run.u[0].size(); ++k) {
    std::fprintf(c, "%zu,%.17g,%.17g,%.17g,%.17g", k, run.u[0][k], run.u[1][k], run.y[0][k], run.y[1][k]);
    if (run.closed_loop) std::fprintf(c, ",%.17g,%.17g", run.r[0][k], run.r[1][k]);
    std::fputc('\n', c);
  }
  std::fclose(c);
}

}  // namespace xystage_control::identification
