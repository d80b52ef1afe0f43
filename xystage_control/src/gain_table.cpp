#include "xystage_control/gain_table.h"

#include <cstdio>

namespace xystage_control {
namespace {

template <int N>
double notchFrequency(const PidGains& g) { return g.notches[N].frequency; }
template <int N>
void setNotchFrequency(PidGains& g, double v) { g.notches[N].frequency = v; }
template <int N>
double notchWidth(const PidGains& g) { return g.notches[N].width; }
template <int N>
void setNotchWidth(PidGains& g, double v) { g.notches[N].width = v; }
template <int N>
double notchDepth(const PidGains& g) { return g.notches[N].depth; }
template <int N>
void setNotchDepth(PidGains& g, double v) { g.notches[N].depth = v; }

using K = GainField::Kind;
using F = GainField::Fallback;

static_assert(kMaxNotches == 2, "the gain table names two notches per axis (and so does cfg/Gains.cfg)");

const GainTable kTable{{
    {"kp", "V/m", K::kNumber, F::kDerived, 0.0, [](const PidGains& g) { return g.kp; },
     [](PidGains& g, double v) { g.kp = v; }},
    {"ki", "V/(m s)", K::kNumber, F::kDerived, 0.0, [](const PidGains& g) { return g.ki; },
     [](PidGains& g, double v) { g.ki = v; }},
    {"kd", "V s/m", K::kNumber, F::kDerived, 0.0, [](const PidGains& g) { return g.kd; },
     [](PidGains& g, double v) { g.kd = v; }},
    {"derivative_filter_time", "s", K::kNumber, F::kDerived, 0.0,
     [](const PidGains& g) { return g.derivative_filter_time; },
     [](PidGains& g, double v) { g.derivative_filter_time = v; }},
    {"anti_windup", "", K::kAntiWindup, F::kFixed, static_cast<double>(AntiWindup::kConditionalIntegration),
     [](const PidGains& g) { return static_cast<double>(g.anti_windup); },
     [](PidGains& g, double v) { g.anti_windup = static_cast<AntiWindup>(static_cast<int>(v)); }},
    {"tracking_time", "s", K::kNumber, F::kDerived, 0.0, [](const PidGains& g) { return g.tracking_time; },
     [](PidGains& g, double v) { g.tracking_time = v; }},
    {"notch1/frequency", "Hz", K::kNumber, F::kFixed, 0.0, notchFrequency<0>, setNotchFrequency<0>},
    {"notch1/width", "Hz", K::kNumber, F::kFixed, 50.0, notchWidth<0>, setNotchWidth<0>},
    {"notch1/depth", "", K::kNumber, F::kFixed, 0.0, notchDepth<0>, setNotchDepth<0>},
    {"notch2/frequency", "Hz", K::kNumber, F::kFixed, 0.0, notchFrequency<1>, setNotchFrequency<1>},
    {"notch2/width", "Hz", K::kNumber, F::kFixed, 50.0, notchWidth<1>, setNotchWidth<1>},
    {"notch2/depth", "", K::kNumber, F::kFixed, 0.0, notchDepth<1>, setNotchDepth<1>},
}};

}  // namespace

const GainTable& gainTable() { return kTable; }

std::string reconfigureName(const std::string& axis, const GainField& field) {
  std::string name = axis + "_" + field.key;
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  return name;
}

const char* antiWindupName(AntiWindup a) {
  return a == AntiWindup::kBackCalculation ? "back_calculation" : "conditional_integration";
}

bool antiWindupFromName(const std::string& name, AntiWindup* out) {
  if (name == "back_calculation") {
    *out = AntiWindup::kBackCalculation;
  } else if (name == "conditional_integration") {
    *out = AntiWindup::kConditionalIntegration;
  } else {
    return false;
  }
  return true;
}

std::string describeGains(const PidGains& gains, const GainSources* sources) {
  static const char* const kSourceNames[] = {"from YAML", "derived", "default"};
  std::string out;
  for (std::size_t i = 0; i < kTable.size(); ++i) {
    const GainField& f = kTable[i];
    char value[64];
    if (f.kind == K::kAntiWindup) {
      std::snprintf(value, sizeof(value), "%s", antiWindupName(gains.anti_windup));
    } else {
      std::snprintf(value, sizeof(value), "%.4g%s%s", f.get(gains), *f.unit ? " " : "", f.unit);
    }
    out += (i == 0 ? "" : ", ") + std::string(f.key) + " " + value;
    if (sources != nullptr) out += std::string(" (") + kSourceNames[static_cast<int>((*sources)[i])] + ")";
  }
  return out;
}

}  // namespace xystage_control
