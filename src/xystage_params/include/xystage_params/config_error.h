// What a config struct's validate() throws: the rule that was broken and the FIELDS it concerns, as paths
// in the struct ("realtime_priority", "safety.voltage_max[1]", "nominal[0]"). ROS-free. The loader
// (param_tree.h) knows which parameter key and file each field came from and turns this into an error the
// user can act on; a ROS-free caller gets what() = "field: rule". Header-only, so that ROS-free cores need
// only this package's include folder.
//
// Rule for cross-constraints: a rule relating several fields names all of them, in the order its text
// mentions them, so that the key the user changed is always in the message whichever it was.
#pragma once

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace xystage_params {

class ConfigError : public std::invalid_argument {
 public:
  ConfigError(const std::string& field, const std::string& rule) : ConfigError(std::vector<std::string>{field}, rule) {}
  /// fields: every field the rule relates (at least one).
  ConfigError(std::vector<std::string> fields, const std::string& rule)
      : std::invalid_argument(describe(fields, rule)), fields_(std::move(fields)), rule_(rule) {}

  const std::vector<std::string>& fields() const { return fields_; }
  const std::string& rule() const { return rule_; }
  /// The same error with `prefix` put before every field ("limits." for a nested struct's validate()).
  ConfigError prefixed(const std::string& prefix) const {
    std::vector<std::string> fields = fields_;
    for (std::string& f : fields) f = prefix + f;
    return ConfigError(fields, rule_);
  }

 private:
  static std::string describe(const std::vector<std::string>& fields, const std::string& rule) {
    std::string s;
    for (const std::string& f : fields) s += (s.empty() ? "" : ", ") + f;
    return s + ": " + rule;
  }

  std::vector<std::string> fields_;
  std::string rule_;
};

/// Throws ConfigError(field, rule) unless ok.
inline void require(bool ok, const std::string& field, const std::string& rule) {
  if (!ok) throw ConfigError(field, rule);
}
/// A rule relating several fields (a cross-constraint): throws ConfigError(fields, rule) unless ok.
inline void requireRelated(bool ok, std::vector<std::string> fields, const std::string& rule) {
  if (!ok) throw ConfigError(std::move(fields), rule);
}

/// Runs `validate` (a nested struct's validate()) and rethrows its ConfigError with `prefix` on its fields.
template <class F>
void nested(const std::string& prefix, F&& validate) {
  try {
    validate();
  } catch (const ConfigError& e) {
    throw e.prefixed(prefix);
  }
}

/// "[i]" appended: field paths of array elements.
inline std::string element(const std::string& field, int i) {
  return field + "[" + std::to_string(i) + "]";
}

/// A number written as text: YAML 1.1 (PyYAML, hence rosparam) reads 3.206e4 (an exponent without a sign) as
/// a string. Accepts decimal notation only ("1.5", "-2", "3.206e4", "1E-6"), the whole text; never "nan",
/// "inf", hex or surrounding blanks. Returns false otherwise.
inline bool parseNumber(const std::string& text, double* value) {
  // Grammar: [+-] digits [. digits] [(e|E) [+-] digits], with at least one digit in the mantissa.
  std::size_t i = 0;
  const std::size_t n = text.size();
  auto digits = [&] {
    const std::size_t start = i;
    while (i < n && text[i] >= '0' && text[i] <= '9') ++i;
    return i - start;
  };
  if (i < n && (text[i] == '+' || text[i] == '-')) ++i;
  std::size_t mantissa = digits();
  if (i < n && text[i] == '.') {
    ++i;
    mantissa += digits();
  }
  if (mantissa == 0) return false;
  if (i < n && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < n && (text[i] == '+' || text[i] == '-')) ++i;
    if (digits() == 0) return false;
  }
  if (i != n) return false;
  const double v = std::strtod(text.c_str(), nullptr);
  if (!std::isfinite(v)) return false;
  *value = v;
  return true;
}

}  // namespace xystage_params
