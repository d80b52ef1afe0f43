#include "xystage_control/identification/tuning.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "xystage_control/control/gain_table.h"
#include "xystage_control/identification/fit.h"  // polynomialRoots

namespace xystage_control::identification {

namespace {

const char* const kAxis[2] = {"x", "y"};

std::string number(double v) {
  char t[48];
  std::snprintf(t, sizeof(t), "%.6e", v);  // a '.' and a signed exponent: a float for rosparam (YAML 1.1)
  return t;
}

}  // namespace

std::array<AxisTuning, 2> tunePlant(const std::array<xystage_driver::TransferFunction, 2>& plants, double sample_period,
                                    const TuneOptions& options) {
  options.design.validate(sample_period);
  const PidParameterSet set = defaultGainSet(plants, sample_period, options.design);
  std::array<AxisTuning, 2> out;
  const double nyquist = 0.5 / sample_period;
  for (int a = 0; a < 2; ++a) {
    out[a].gains = set[a].gains;
    if (options.notches) {
      int placed = 0;
      for (std::complex<double> p : polynomialRoots(plants[a].denominator())) {
        if (p.imag() <= 0.0) continue;  // one of each pair
        const double wn = std::abs(p), zeta = -p.real() / wn, fn = wn / (2 * M_PI);
        char text[200];
        if (zeta >= options.max_damping || fn <= options.design.crossover_frequency) continue;
        if (fn >= 0.45 * nyquist || placed == kMaxNotches) {
          std::snprintf(text, sizeof(text), "resonance at %.0f Hz (zeta %.3f) left alone: %s", fn, zeta,
                        placed == kMaxNotches ? "both notches used" : "at or near the Nyquist frequency");
          out[a].notes.push_back(text);
          continue;
        }
        NotchSpec& n = out[a].gains.notches[placed++];
        n.frequency = fn;
        n.width = std::max(2.0 * zeta * fn, 0.05 * fn);  // the resonance's -3 dB bandwidth
        n.depth = options.notch_depth;
        std::snprintf(text, sizeof(text), "notch%d at %.1f Hz, width %.1f Hz, depth %.2f (pole pair zeta %.3f)", placed,
                      n.frequency, n.width, n.depth, zeta);
        out[a].notes.push_back(text);
      }
      if (out[a].notes.empty()) out[a].notes.push_back("no lightly damped pole pair above the crossover: no notch");
    }
    out[a].margins = computeMargins(PidParameters::make(out[a].gains, sample_period),
                                    xystage_driver::DiscreteStateSpace::zeroOrderHold(plants[a], sample_period),
                                    sample_period);
  }
  return out;
}

std::string controllerYaml(const std::array<AxisTuning, 2>& tuning, const TuneOptions& options,
                           const std::string& base_yaml, const std::string& plant_source,
                           const std::string& hysteresis_file) {
  YAML::Node base;
  try {
    base = YAML::LoadFile(base_yaml);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(base_yaml + ": cannot be read as YAML: " + e.what());
  }
  if (!hysteresis_file.empty()) base["feedforward"]["hysteresis_file"] = hysteresis_file;
  std::ostringstream s;
  s << "# Controller gains computed by xystage_tune from " << plant_source << " (schema of config/controller.yaml):\n"
       "# the default rule (a PI crossing 0 dB at gain_design/crossover_frequency with gain_design/phase_margin), kp\n"
       "# and ki written explicitly so that they replace the ones derived from the nominal plant.\n";
  for (int a = 0; a < 2; ++a) s << "# " << kAxis[a] << ": " << describeMargins(tuning[a].margins) << "\n";
  s << "gain_design:\n  crossover_frequency: " << number(options.design.crossover_frequency)
    << "   # Hz\n  phase_margin: " << number(options.design.phase_margin) << "          # deg\n";
  const GainTable& table = gainTable();
  for (int a = 0; a < 2; ++a) {
    s << kAxis[a] << ":\n";
    const PidGains& g = tuning[a].gains;
    for (std::size_t i = 0; i < table.size(); ++i) {
      const std::string key = table[i].key;
      if (key.find('/') != std::string::npos) continue;  // notches below
      if (table[i].kind == GainField::Kind::kAntiWindup)
        s << "  " << key << ": " << antiWindupName(g.anti_windup) << "\n";
      else
        s << "  " << key << ": " << number(table[i].get(g)) << "   # " << table[i].unit << "\n";
    }
    for (int k = 0; k < kMaxNotches; ++k) {
      const NotchSpec& n = g.notches[k];
      s << "  notch" << k + 1 << ": {frequency: " << number(n.frequency) << ", width: "
        << number(n.width > 0.0 ? n.width : 50.0) << ", depth: " << number(n.depth) << "}\n";
    }
  }
  for (const auto& kv : base) {
    const std::string key = kv.first.as<std::string>();
    if (key == "gain_design" || key == "x" || key == "y") continue;
    YAML::Node one;
    one[key] = kv.second;
    YAML::Emitter e;
    e << one;
    s << e.c_str() << "\n";
  }
  return s.str();
}

}  // namespace xystage_control::identification
