// How the trajectory builders word a refusal: numbers with their unit, the axis by name. Private to trajectory/.
#pragma once

#include <cstdio>
#include <string>

namespace xystage_control::refusal_text {

inline const char* const kAxisName[2] = {"x", "y"};

inline std::string format(const char* fmt, double a) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), fmt, a);
  return buffer;
}

inline std::string um(double metres) {
  return format("%.4g um", metres * 1e6);
}

/// Sets *why_not (when given) and returns false, for `return fail(why_not, "...")`.
inline bool fail(std::string* why_not, const std::string& reason) {
  if (why_not != nullptr) *why_not = reason;
  return false;
}

}  // namespace xystage_control::refusal_text
