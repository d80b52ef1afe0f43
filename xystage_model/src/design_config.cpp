// The rules of the design configuration (design.h): each lives here once, throws a ConfigError naming its
// field, and is what the loader (config.cpp) reports as the user's key and file.
#include "xystage_model/design.h"

#include <cmath>
#include <string>

#include <nlopt.h>

#include "xystage_params/config_error.h"

namespace xystage_model {
namespace {
using xystage_params::require;
using xystage_params::requireRelated;

bool positive(double v) {
  return std::isfinite(v) && v > 0.0;
}
}  // namespace

void Actuator::validate() const {
  require(positive(stiffness), "stiffness", "must be finite and > 0 N/m");
  require(positive(nominal_stroke), "nominal_stroke", "must be finite and > 0 m");
  require(std::isfinite(preload) && preload >= 0.0, "preload", "must be finite and >= 0 N");
  require(positive(push_force), "push_force", "must be finite and > 0 N");
}

void DesignLimits::validate() const {
  require(positive(safety_factor), "safety_factor", "must be finite and > 0");
  require(positive(stress_concentration_factor), "stress_concentration_factor", "must be finite and > 0");
  require(positive(min_workspace), "min_workspace", "must be finite and > 0 m");
  require(positive(max_force_fraction), "max_force_fraction", "must be finite and > 0");
  require(positive(min_frequency_ratio), "min_frequency_ratio", "must be finite and > 0");
  require(positive(min_length_over_thickness), "min_length_over_thickness", "must be finite and > 0");
  require(positive(min_translational_frequency), "min_translational_frequency", "must be finite and > 0 Hz");
  require(min_end_effector_energy_fraction >= 0.0 && min_end_effector_energy_fraction <= 1.0,
          "min_end_effector_energy_fraction", "must lie in [0, 1]");
  xystage_params::nested("lower_bound.", [&] { lower_bound.validate(); });
  xystage_params::nested("upper_bound.", [&] { upper_bound.validate(); });
  requireRelated(lower_bound.length < upper_bound.length, {"lower_bound.hinge_length", "upper_bound.hinge_length"},
                 "lower_bound hinge_length must be below upper_bound's");
  requireRelated(lower_bound.width < upper_bound.width, {"lower_bound.hinge_width", "upper_bound.hinge_width"},
                 "lower_bound hinge_width must be below upper_bound's");
  requireRelated(lower_bound.thickness < upper_bound.thickness,
                 {"lower_bound.hinge_thickness", "upper_bound.hinge_thickness"},
                 "lower_bound hinge_thickness must be below upper_bound's");
}

void DesignConfig::validate() const {
  xystage_params::nested("actuator.", [&] { actuator.validate(); });
  xystage_params::nested("limits.", [&] { limits.validate(); });
}

void OptimizerConfig::validate() const {
  const nlopt_algorithm a = nlopt_algorithm_from_string(algorithm.c_str());
  require(a == NLOPT_LN_COBYLA || a == NLOPT_LD_SLSQP || a == NLOPT_LD_MMA || a == NLOPT_LD_CCSAQ, "algorithm",
          "'" + algorithm + "' is not one of LN_COBYLA, LD_SLSQP, LD_MMA, LD_CCSAQ (inequality-constrained)");
  require(positive(relative_tolerance), "relative_tolerance", "must be finite and > 0");
  require(max_evaluations > 0, "max_evaluations", "must be > 0");
  require(positive(constraint_tolerance), "constraint_tolerance", "must be finite and > 0");
  require(positive(active_tolerance), "active_tolerance", "must be finite and > 0");
  require(positive(time_budget), "time_budget", "must be finite and > 0 s");
  require(!start_points.empty(), "start_points", "needs at least one start point");
  require(start_points.size() <= kMaxStartPoints, "start_points",
          std::to_string(start_points.size()) + " given, at most " + std::to_string(kMaxStartPoints));
  for (std::size_t i = 0; i < start_points.size(); ++i) {
    xystage_params::nested(xystage_params::element("start_points", static_cast<int>(i)) + ".",
                           [&] { start_points[i].validate(); });
  }
}

}  // namespace xystage_model
