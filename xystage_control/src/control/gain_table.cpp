#include "xystage_control/control/gain_table.h"

#include <cmath>
#include <cstdio>

namespace xystage_control {
namespace {

template <int N>
double notchFrequency(const PidGains& g) {
  return g.notches[N].frequency;
}
template <int N>
void setNotchFrequency(PidGains& g, double v) {
  g.notches[N].frequency = v;
}
template <int N>
double notchWidth(const PidGains& g) {
  return g.notches[N].width;
}
template <int N>
void setNotchWidth(PidGains& g, double v) {
  g.notches[N].width = v;
}
template <int N>
double notchDepth(const PidGains& g) {
  return g.notches[N].depth;
}
template <int N>
void setNotchDepth(PidGains& g, double v) {
  g.notches[N].depth = v;
}

using K = GainField::Kind;
using F = GainField::Fallback;

static_assert(kMaxNotches == 2, "the gain table names two notches per axis (and so does cfg/Gains.cfg)");

const GainTable kTable{{
    {"kp", "V/m", K::kNumber, F::kDerived, 0.0, [](const PidGains& g) { return g.kp; },
     [](PidGains& g, double v) { g.kp = v; }, 0.0, 1.0e9},
    {"ki", "V/(m s)", K::kNumber, F::kDerived, 0.0, [](const PidGains& g) { return g.ki; },
     [](PidGains& g, double v) { g.ki = v; }, 0.0, 1.0e12},
    {"kd", "V s/m", K::kNumber, F::kDerived, 0.0, [](const PidGains& g) { return g.kd; },
     [](PidGains& g, double v) { g.kd = v; }, 0.0, 1.0e5},
    {"derivative_filter_time", "s", K::kNumber, F::kDerived, 0.0,
     [](const PidGains& g) { return g.derivative_filter_time; },
     [](PidGains& g, double v) { g.derivative_filter_time = v; }, 0.0, 0.1},
    {"anti_windup", "", K::kAntiWindup, F::kFixed, static_cast<double>(AntiWindup::kConditionalIntegration),
     [](const PidGains& g) { return static_cast<double>(g.anti_windup); },
     [](PidGains& g, double v) { g.anti_windup = static_cast<AntiWindup>(static_cast<int>(v)); }, 0.0, 1.0},
    {"tracking_time", "s", K::kNumber, F::kDerived, 0.0, [](const PidGains& g) { return g.tracking_time; },
     [](PidGains& g, double v) { g.tracking_time = v; }, 0.0, 1.0},
    {"notch1/frequency", "Hz", K::kNumber, F::kFixed, 0.0, notchFrequency<0>, setNotchFrequency<0>, 0.0, 9999.0},
    {"notch1/width", "Hz", K::kNumber, F::kFixed, 50.0, notchWidth<0>, setNotchWidth<0>, 0.1, 5000.0},
    {"notch1/depth", "", K::kNumber, F::kFixed, 0.0, notchDepth<0>, setNotchDepth<0>, 0.0, 0.99},
    {"notch2/frequency", "Hz", K::kNumber, F::kFixed, 0.0, notchFrequency<1>, setNotchFrequency<1>, 0.0, 9999.0},
    {"notch2/width", "Hz", K::kNumber, F::kFixed, 50.0, notchWidth<1>, setNotchWidth<1>, 0.1, 5000.0},
    {"notch2/depth", "", K::kNumber, F::kFixed, 0.0, notchDepth<1>, setNotchDepth<1>, 0.0, 0.99},
}};

}  // namespace

const GainTable& gainTable() {
  return kTable;
}

std::string reconfigureName(const std::string& axis, const GainField& field) {
  std::string name = axis + "_" + field.key;
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  return name;
}

std::string checkGainValues(const PidGains& gains, const std::string& axis, const std::string& prefix) {
  char text[256];
  for (const GainField& f : kTable) {
    const double v = f.get(gains);
    const std::string key = prefix + reconfigureName(axis, f);
    const char* unit = *f.unit != '\0' ? f.unit : "";
    if (!std::isfinite(v) || std::abs(v) >= kReconfigureBound) {
      // dynamic_reconfigure turns +-inf into the .cfg bound before we see it.
      std::snprintf(text, sizeof text, "%s is not finite (%s)", key.c_str(),
                    std::isnan(v) ? "NaN" : (v > 0 ? "+inf" : "-inf"));
      return text;
    }
    // A notch's width and depth matter only while it is on (pid.cpp validates them then, too).
    const std::string k = f.key;
    const bool idle_notch =
        k.rfind("notch", 0) == 0 && k.find("/frequency") == std::string::npos && !gains.notches[k[5] - '1'].enabled();
    if (!idle_notch && (v < f.min || v > f.max)) {
      std::snprintf(text, sizeof text, "%s = %g %s is outside its range %g .. %g %s", key.c_str(), v, unit, f.min,
                    f.max, unit);
      return text;
    }
  }
  return "";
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
