// The dynamic_reconfigure side of the controller's gains: seeding the server from the gains in force, and mapping
// a GainsConfig back to PidGains through the one gain table, accepted by the same rule as at start-up.
#include "controller_config.h"

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <boost/any.hpp>

#include "xystage_control/control/gain_acceptance.h"
#include "xystage_control/control/gain_table.h"

namespace xystage_control {
namespace {
const char* const kAxisNames[2] = {"x", "y"};
}  // namespace

void seedReconfigure(const ros::NodeHandle& pnh, const PidParameterSet& gains) {
  for (int a = 0; a < 2; ++a) {
    for (const GainField& f : gainTable()) {
      const std::string name = reconfigureName(kAxisNames[a], f);
      const double v = f.get(gains[a].gains);
      if (f.kind == GainField::Kind::kAntiWindup) {
        pnh.setParam(name, static_cast<int>(v));
      } else {
        pnh.setParam(name, v);
      }
      // The ranges the callback enforces (the .cfg's own are +-1e300): what `stage_client gains get` prints.
      pnh.setParam("gain_ranges/" + name + "/min", f.min);
      pnh.setParam("gain_ranges/" + name + "/max", f.max);
      pnh.setParam("gain_ranges/" + name + "/unit", std::string(f.unit));
    }
  }
}

std::string acceptReconfigure(const GainsConfig& c, const ControllerConfig& config, const std::string& prefix,
                              PidParameterSet* next, std::array<LoopMargins, 2>* margins,
                              std::vector<std::string>* warnings) {
  std::string why;
  try {
    for (int a = 0; a < 2 && why.empty(); ++a) {
      const PidGains g = gainsFromReconfigure(c, a, config.gains[a].gains);
      why = checkGainValues(g, kAxisNames[a], prefix);
      if (!why.empty()) break;
      const GainAcceptance check =
          acceptGains(g, config.builder->inverse(a).discretePlant(), config.sample_period, config.allow_unstable_gains);
      (*next)[a] = check.parameters;
      (*margins)[a] = check.margins;
      if (check.shortfall.empty()) continue;
      if (check.accepted) {
        warnings->push_back(std::string(kAxisNames[a]) + " axis gains accepted although " + check.shortfall + " (" +
                            prefix + "allow_unstable_gains is true)");
      } else {
        why = std::string(kAxisNames[a]) + " axis: " + check.shortfall + "; set " + prefix +
              "allow_unstable_gains to true to apply such gains anyway";
      }
    }
  } catch (const std::invalid_argument& e) {
    why = e.what();
  }
  return why;
}

PidGains gainsFromReconfigure(const GainsConfig& config, int axis, PidGains base) {
  // The generated config's own description of its parameters: name -> value.
  std::map<std::string, double> values;
  for (const GainsConfig::AbstractParamDescriptionConstPtr& p : GainsConfig::__getParamDescriptions__()) {
    boost::any v;
    p->getValue(config, v);
    if (const double* d = boost::any_cast<double>(&v)) values[p->name] = *d;
    if (const int* i = boost::any_cast<int>(&v)) values[p->name] = *i;
  }
  for (const GainField& f : gainTable()) {
    const std::string name = reconfigureName(kAxisNames[axis], f);
    const auto it = values.find(name);
    if (it == values.end()) throw std::invalid_argument("cfg/Gains.cfg has no numeric parameter " + name);
    f.set(base, it->second);
  }
  return base;
}

}  // namespace xystage_control
