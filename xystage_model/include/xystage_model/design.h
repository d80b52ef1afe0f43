// The design checks of Sec. IV.A (stress Eq. 33, workspace Eq. 34, driving force, frequency ratio,
// l >= 15 t, parameter ranges) and the optimisation of (l, b, t) that maximises the translational
// natural frequency under them (the paper used MATLAB's fmincon; here NLopt). ROS-free.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "xystage_model/mechanism.h"
#include "xystage_model/stage_model.h"

namespace xystage_model {
/// The PZT of Eq. (34) (P-840.30 in the paper).
struct Actuator {
  double stiffness = 0.0;       ///< K_p, N/m
  double nominal_stroke = 0.0;  ///< Delta L_nom, m
  double preload = 0.0;         ///< F_pre, N (not considered in the paper's design)
  double push_force = 0.0;      ///< N, push force capacity

  /// Throws xystage_params::ConfigError naming the field: stiffness, nominal_stroke, push_force > 0,
  /// preload >= 0, all finite.
  void validate() const;
};

struct DesignLimits {
  double safety_factor = 2.5;                      ///< n of Eq. (33)
  double stress_concentration_factor = 2.0;        ///< K of Eq. (33) used in the design
  double min_workspace = 4.0e-5;                   ///< m, Table I
  double max_force_fraction = 0.1;                 ///< max driving force <= fraction * push force
  double min_frequency_ratio = 2.0;                ///< rotational / translational
  double min_length_over_thickness = 15.0;         ///< l >= 15 t
  double min_translational_frequency = 250.0;      ///< Hz, Table I
  HingeSection lower_bound{0.008, 0.018, 0.0006};  ///< m, Sec. IV.A (5)
  HingeSection upper_bound{0.020, 0.025, 0.0015};
  /// Modes in which the end-effector carries less kinetic energy than this are local limb modes.
  double min_end_effector_energy_fraction = 0.25;

  /// Throws xystage_params::ConfigError naming the field: every factor and minimum finite and > 0, the
  /// energy fraction in [0, 1], both bounds valid sections with each lower bound below its upper bound.
  void validate() const;
};

struct DesignConfig {
  Actuator actuator;
  DesignLimits limits;
  /// actuator.validate() and limits.validate(), fields prefixed "actuator." / "limits.".
  void validate() const;
};

struct ConstraintResult {
  std::string name;
  double value = 0.0;  ///< satisfied when value <= limit
  double limit = 0.0;
  std::string unit;
  bool satisfied = false;
  bool active = false;
};

struct DesignEvaluation {
  HingeSection section;
  Vector6d output_stiffness = Vector6d::Zero();  ///< diagonal of the condensed end-effector stiffness
  InputOutputCompliance input_output;
  std::vector<double> natural_frequencies;  ///< Hz, stage modes, lowest first
  std::vector<Mode> stage_modes;
  double translational_frequency = 0.0;  ///< Hz
  double rotational_frequency = 0.0;     ///< Hz
  double input_stiffness = 0.0;          ///< K_s of Eq. (34), N/m, along the input at the input body
  double input_stroke = 0.0;             ///< m, Eq. (34) at the input body
  double workspace = 0.0;                ///< m, end-effector stroke of one axis
  double max_driving_force = 0.0;        ///< N
  double max_hinge_deflection = 0.0;     ///< m, largest in-plane hinge deflection, both axes at full stroke
  std::string most_stressed_hinge;       ///< where the nominal stress occurs (both axes at full stroke)
  double single_axis_stress = 0.0;       ///< Pa, Eq. (33) with K = 1, one axis at full stroke (the paper's case)
  double nominal_stress = 0.0;           ///< Pa, Eq. (33) with K = 1, worst of one axis / both axes
  double max_stress = 0.0;               ///< Pa, Eq. (33) with the stress concentration factor
  double allowable_stress = 0.0;         ///< Pa, sigma_Y / n
  std::vector<ConstraintResult> constraints;
  bool feasible = false;
};

/// Evaluates every Sec. IV.A check at one design point. 'parameters.section' is the design point.
/// Throws std::invalid_argument for an invalid section, material or config (config.validate()).
DesignEvaluation evaluateDesign(const Mechanism& mechanism, const ModelParameters& parameters,
                                const DesignConfig& config);

/// Constraint values normalised so that g <= 0 is feasible, in the order of DesignEvaluation::constraints
/// (excluding the parameter ranges, which are bounds).
std::vector<double> normalisedConstraints(const DesignEvaluation& evaluation, const DesignConfig& config);

struct OptimizerConfig {
  std::string algorithm = "LN_COBYLA";  ///< NLopt algorithm name (derivative-free, with inequality constraints)
  double relative_tolerance = 1e-6;     ///< on the scaled variables
  int max_evaluations = 2000;
  double constraint_tolerance = 1e-6;  ///< NLopt's tolerance on g <= 0
  double active_tolerance = 2e-3;      ///< |g| below this at the optimum = an active constraint
  std::vector<HingeSection> start_points;
  double time_budget = 30.0;  ///< s of wall time for the whole call (NLopt's maxtime; later starts are skipped)

  /// Throws xystage_params::ConfigError naming the field: an inequality-constrained algorithm (LN_COBYLA,
  /// LD_SLSQP, LD_MMA, LD_CCSAQ), tolerances > 0, max_evaluations > 0, time_budget finite and > 0, 1 to
  /// kMaxStartPoints start points, each a valid section.
  void validate() const;
};

/// Plausible hinge sizes for a flexure stage of this kind: l, b and t each within
/// [kMinSectionSize, kMaxSectionSize] m (10 um .. 1 m) and t < l. Outside them the model has no meaning
/// (and at 1e300 m or 1e-12 m the stiffness matrix is numerically singular).
constexpr double kMinSectionSize = 1e-5;  ///< m
constexpr double kMaxSectionSize = 1.0;   ///< m
/// At most this many start points per optimisation (each costs ~0.5-1 s).
constexpr std::size_t kMaxStartPoints = 16;

/// Empty when 's' is plausible, otherwise the reason naming the field, e.g.
/// "design.hinge_thickness: 1e-12 m is outside 1e-05 .. 1 m". 'field' prefixes the member name.
std::string implausibleSection(const HingeSection& s, const std::string& field);

/// How an NLopt result code reads: failed for every code < 0 (FAILURE, INVALID_ARGS, OUT_OF_MEMORY,
/// ROUNDOFF_LIMITED, FORCED_STOP); 'reason' is NLopt's name, then 'detail' (its error message) if any.
struct NloptOutcome {
  bool failed = false;
  bool out_of_time = false;  ///< MAXTIME_REACHED
  std::string reason;
};
NloptOutcome nloptOutcome(int code, const std::string& detail = "");

struct OptimizationRun {
  HingeSection start;
  HingeSection optimum;
  DesignEvaluation evaluation;
  std::string status;  ///< NLopt's result name (with its error message when it failed)
  bool failed = false;  ///< NLopt returned a code < 0 or threw; never chosen as the best run
  bool converged = false;
  int evaluations = 0;
  std::vector<std::string> active_constraints;
};

struct OptimizationResult {
  std::vector<OptimizationRun> runs;  ///< one per start point
  int best = -1;                      ///< index of the feasible run with the highest frequency, -1 if none
  int total_evaluations = 0;
  std::string algorithm;
  bool budget_exhausted = false;  ///< the time budget stopped a run or skipped start points
  int skipped_start_points = 0;   ///< not started because the budget was spent
};

/// Maximises the translational frequency over (l, b, t) within config.limits' bounds from every start
/// point, within optimizer.time_budget. Throws std::invalid_argument (a ConfigError from the configs'
/// validate()) for a configuration they refuse, and for a start point outside the bounds.
OptimizationResult optimizeDesign(const Mechanism& mechanism, const ModelParameters& parameters,
                                  const DesignConfig& config, const OptimizerConfig& optimizer);

}  // namespace xystage_model
