// How the trajectory builders word a refusal: numbers with their unit, the axis by name. Private to trajectory/.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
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

/// `value` with the fewest significant digits (3 or more) that keep it on the same side of lo .. hi as it is, so
/// that a bound just outside the range never prints as its edge ("10.004", not "10").
inline std::string sided(double value, double lo, double hi) {
  const auto side = [&](double v) { return v < lo ? -1 : (v > hi ? 1 : 0); };
  char buffer[64];
  for (int digits = 3; digits <= 17; ++digits) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", digits, value);
    if (side(std::strtod(buffer, nullptr)) == side(value)) break;
  }
  return buffer;
}

/// The smallest number of 3 significant digits that is >= x (> 0): printed with %g it reads back exactly.
inline double roundUp3(double x) {
  const double scale = std::pow(10.0, std::floor(std::log10(x)) - 2.0);
  double up = std::strtod(format("%.3g", std::ceil(x / scale * (1.0 - 1e-12)) * scale).c_str(), nullptr);
  if (up < x) up = std::strtod(format("%.3g", up + scale).c_str(), nullptr);
  return up;
}

/// The largest number of 3 significant digits that is <= x (> 0).
inline double roundDown3(double x) {
  const double scale = std::pow(10.0, std::floor(std::log10(x)) - 2.0);
  double down = std::strtod(format("%.3g", std::floor(x / scale * (1.0 + 1e-12)) * scale).c_str(), nullptr);
  if (down > x) down = std::strtod(format("%.3g", down - scale).c_str(), nullptr);
  return down;
}

/// Sets *why_not (when given) and returns false, for `return fail(why_not, "...")`.
inline bool fail(std::string* why_not, const std::string& reason) {
  if (why_not != nullptr) *why_not = reason;
  return false;
}

}  // namespace xystage_control::refusal_text
