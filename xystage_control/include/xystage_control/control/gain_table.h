// The one place where each PID gain of an axis is named: its key, unit, where its value comes from when the
// YAML does not give it, and which PidGains member it is. The YAML reader (<axis>/<key>), the
// dynamic_reconfigure mapping (<axis>_<key with '/' -> '_'>, defined in cfg/Gains.cfg; a test checks that
// the generated GainsConfig lists exactly these names) and the log lines all iterate over this table.
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "xystage_control/control/pid.h"

namespace xystage_control {

struct GainField {
  enum class Kind { kNumber, kAntiWindup };  ///< kAntiWindup: a name in YAML, an int enum in dynamic_reconfigure
  enum class Fallback { kDerived, kFixed };  ///< absent from YAML: the design rule's value, or `fixed`
  const char* key;                           ///< "kp", "notch1/frequency"
  const char* unit;                          ///< SI unit for the log ("" for the anti-windup choice)
  Kind kind;
  Fallback fallback;
  double fixed;  ///< the fallback value when fallback == kFixed
  double (*get)(const PidGains&);
  void (*set)(PidGains&, double);  ///< kAntiWindup: the AntiWindup value as a number
  double min;  ///< accepted range (inclusive), SI; dynamic_reconfigure's own .cfg range is wider (checkGainValues)
  double max;
};

constexpr std::size_t kGainFieldCount = 6 + 3 * kMaxNotches;
using GainTable = std::array<GainField, kGainFieldCount>;
const GainTable& gainTable();

/// Where each field's value came from, for the start-up log.
enum class GainSource { kYaml, kDerived, kDefault };
using GainSources = std::array<GainSource, kGainFieldCount>;

/// dynamic_reconfigure parameter name of `field` on `axis` ("x", "y"): "x_notch1_frequency".
std::string reconfigureName(const std::string& axis, const GainField& field);

/// dynamic_reconfigure clamps every value to the .cfg range before our callback sees it, so Gains.cfg declares
/// +-kReconfigureBound and the real range is checked here: a value at that bound is a clamped +-inf.
constexpr double kReconfigureBound = 1.0e300;

/// Empty when every field of `gains` is finite and inside its table range; otherwise the first offending field,
/// named as `prefix` + reconfigureName(axis, field) (e.g. prefix "/xystage/controller/" gives the full key),
/// with the value and the range.
std::string checkGainValues(const PidGains& gains, const std::string& axis, const std::string& prefix = "");

/// "back_calculation" / "conditional_integration".
const char* antiWindupName(AntiWindup a);
/// False for any other name.
bool antiWindupFromName(const std::string& name, AntiWindup* out);

/// "kp 1.239e+07 V/m, ki ..." over the whole table; with `sources`, each value says where it came from.
std::string describeGains(const PidGains& gains, const GainSources* sources = nullptr);

}  // namespace xystage_control
