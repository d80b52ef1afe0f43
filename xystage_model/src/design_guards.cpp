// The guards of the design services: plausible hinge sizes and how NLopt's result codes read.
#include "xystage_model/design.h"

#include <sstream>
#include <utility>

#include <nlopt.h>

namespace xystage_model {
namespace {
std::string resultName(int r) {
  const char* name = nlopt_result_to_string(static_cast<nlopt_result>(r));
  return name ? name : "UNKNOWN";
}

std::string formatMetres(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}
}  // namespace

std::string implausibleSection(const HingeSection& s, const std::string& field) {
  const std::pair<const char*, double> members[] = {
      {"hinge_length", s.length}, {"hinge_width", s.width}, {"hinge_thickness", s.thickness}};
  for (const auto& [name, value] : members) {
    if (!(value >= kMinSectionSize && value <= kMaxSectionSize)) {
      return field + "." + name + ": " + formatMetres(value) + " m is outside " + formatMetres(kMinSectionSize) +
             " .. " + formatMetres(kMaxSectionSize) + " m";
    }
  }
  if (!(s.thickness < s.length)) {
    return field + ".hinge_thickness: " + formatMetres(s.thickness) + " m must be below hinge_length (" +
           formatMetres(s.length) + " m)";
  }
  return "";
}

NloptOutcome nloptOutcome(int code, const std::string& detail) {
  NloptOutcome o;
  o.failed = code < 0;
  o.out_of_time = code == NLOPT_MAXTIME_REACHED;
  o.reason = resultName(code);
  if (!detail.empty()) {
    o.reason += " (" + detail + ")";
  }
  return o;
}

}  // namespace xystage_model
