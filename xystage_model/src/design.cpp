#include "xystage_model/design.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include <nlopt.hpp>

namespace xystage_model {
namespace {
constexpr double kSatisfiedRelativeTolerance = 1e-6;

ConstraintResult upperLimit(const std::string& name, double value, double limit, const std::string& unit) {
  ConstraintResult c;
  c.name = name;
  c.value = value;
  c.limit = limit;
  c.unit = unit;
  c.satisfied = value <= limit + kSatisfiedRelativeTolerance * std::abs(limit);
  return c;
}

// "value >= limit" is stated as "-value <= -limit" (the DesignConstraint convention).
ConstraintResult lowerLimit(const std::string& name, double value, double limit, const std::string& unit) {
  return upperLimit(name, -value, -limit, unit);
}

void validateLimits(const DesignConfig& config) {
  const Actuator& a = config.actuator;
  const DesignLimits& l = config.limits;
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(a.stiffness) || !positive(a.nominal_stroke) || !positive(a.push_force) || !std::isfinite(a.preload) ||
      a.preload < 0.0) {
    throw std::invalid_argument("actuator stiffness, nominal_stroke and push_force must be > 0, preload >= 0");
  }
  if (!positive(l.safety_factor) || !positive(l.stress_concentration_factor) || !positive(l.min_workspace) ||
      !positive(l.max_force_fraction) || !positive(l.min_frequency_ratio) || !positive(l.min_length_over_thickness) ||
      !std::isfinite(l.min_translational_frequency) || !std::isfinite(l.min_end_effector_energy_fraction)) {
    throw std::invalid_argument("design limits must be finite and > 0");
  }
}
}  // namespace

DesignEvaluation evaluateDesign(const Mechanism& mechanism, const ModelParameters& parameters,
                                const DesignConfig& config) {
  validateLimits(config);
  const StageModel model(mechanism, parameters);
  const HingeSection& s = parameters.section;
  const Material& mat = parameters.material;
  const DesignLimits& lim = config.limits;
  const Actuator& pzt = config.actuator;
  DesignEvaluation ev;
  ev.section = s;

  const int ee = mechanism.endEffector();
  ev.output_stiffness = model.outputStiffness(ee).diagonal();
  ev.input_output = model.inputOutputCompliance();

  ev.stage_modes = stageModes(model.modes(), lim.min_end_effector_energy_fraction);
  for (const Mode& m : ev.stage_modes) {
    ev.natural_frequencies.push_back(m.frequency);
  }
  const double min_fraction = lim.min_end_effector_energy_fraction;
  const Mode* translational = lowestMode(ev.stage_modes, {Motion::kX, Motion::kY}, min_fraction);
  const Mode* rotational =
      lowestMode(ev.stage_modes, {Motion::kThetaX, Motion::kThetaY, Motion::kThetaZ}, min_fraction);
  ev.translational_frequency = translational ? translational->frequency : 0.0;
  ev.rotational_frequency = rotational ? rotational->frequency : 0.0;

  // Eq. (34) per input: the PZT pushes its input body against the stage's stiffness along the input.
  std::vector<Eigen::VectorXd> axis_loads;
  ev.workspace = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < 2; ++k) {
    const double compliance = model.inputCompliance(k);
    const double stiffness = 1.0 / compliance;
    const double stroke = (pzt.stiffness * pzt.nominal_stroke - pzt.preload) / (stiffness + pzt.stiffness);
    const double force = stiffness * stroke;
    const double transmission = ev.input_output.direct(k, k) / compliance;  // end-effector per input motion
    if (k == 0) {
      ev.input_stiffness = stiffness;
      ev.input_stroke = stroke;
    }
    ev.workspace = std::min(ev.workspace, stroke * transmission);
    ev.max_driving_force = std::max(ev.max_driving_force, force);
    const Input& in = mechanism.inputs()[k];
    Eigen::VectorXd load = Eigen::VectorXd::Zero(mechanism.dof());
    load.segment<3>(6 * in.body) = force * in.direction;
    axis_loads.push_back(load);
  }

  // Eq. (33), sigma = M / W, with M the largest in-plane bending moment of any hinge (at either end) at
  // full stroke; for a guided leaf this is 3 delta E t / l^2. W = b t^2 / 6. Load cases: each axis alone
  // (the paper's case) and both axes together (the corner of the workspace).
  const Matrix6d k0 = hingeStiffness(s, mat, parameters.shear);
  const std::vector<Eigen::VectorXd> cases{axis_loads[0], axis_loads[1], axis_loads[0] + axis_loads[1]};
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Eigen::VectorXd q = model.statics(cases[c]);
    double case_moment = 0.0;
    for (std::size_t h = 0; h < mechanism.hinges().size(); ++h) {
      const Vector6d deflection = model.hingeDeflection(q, h);
      const Vector6d wrench = k0 * deflection;  // at the tip, hinge frame
      const double moment = std::max(std::abs(wrench(5)), std::abs(wrench(5) + s.length * wrench(1)));
      ev.max_hinge_deflection = std::max(ev.max_hinge_deflection, std::abs(deflection(1)));
      if (moment > case_moment) {
        case_moment = moment;
        if (c == 2) {
          ev.most_stressed_hinge = mechanism.hinges()[h].name;
        }
      }
    }
    const double stress = 6.0 * case_moment / (s.width * s.thickness * s.thickness);
    if (c < 2) {
      ev.single_axis_stress = std::max(ev.single_axis_stress, stress);
    }
    ev.nominal_stress = std::max(ev.nominal_stress, stress);
  }
  ev.max_stress = lim.stress_concentration_factor * ev.nominal_stress;
  ev.allowable_stress = mat.yield_strength / lim.safety_factor;

  const double ratio = ev.translational_frequency > 0.0 ? ev.rotational_frequency / ev.translational_frequency : 0.0;
  ev.constraints = {
      upperLimit("max_stress", ev.max_stress, ev.allowable_stress, "Pa"),
      lowerLimit("workspace", ev.workspace, lim.min_workspace, "m"),
      upperLimit("max_driving_force", ev.max_driving_force, lim.max_force_fraction * pzt.push_force, "N"),
      lowerLimit("frequency_ratio", ratio, lim.min_frequency_ratio, "1"),
      lowerLimit("l_over_t", s.length / s.thickness, lim.min_length_over_thickness, "1"),
      lowerLimit("translational_frequency", ev.translational_frequency, lim.min_translational_frequency, "Hz"),
      lowerLimit("hinge_length_min", s.length, lim.lower_bound.length, "m"),
      upperLimit("hinge_length_max", s.length, lim.upper_bound.length, "m"),
      lowerLimit("hinge_width_min", s.width, lim.lower_bound.width, "m"),
      upperLimit("hinge_width_max", s.width, lim.upper_bound.width, "m"),
      lowerLimit("hinge_thickness_min", s.thickness, lim.lower_bound.thickness, "m"),
      upperLimit("hinge_thickness_max", s.thickness, lim.upper_bound.thickness, "m"),
  };
  ev.feasible =
      std::all_of(ev.constraints.begin(), ev.constraints.end(), [](const ConstraintResult& c) { return c.satisfied; });
  return ev;
}

std::vector<double> normalisedConstraints(const DesignEvaluation& ev, const DesignConfig& config) {
  const DesignLimits& lim = config.limits;
  const double ratio = ev.translational_frequency > 0.0 ? ev.rotational_frequency / ev.translational_frequency : 0.0;
  return {
      ev.max_stress / ev.allowable_stress - 1.0,
      1.0 - ev.workspace / lim.min_workspace,
      ev.max_driving_force / (lim.max_force_fraction * config.actuator.push_force) - 1.0,
      1.0 - ratio / lim.min_frequency_ratio,
      1.0 - ev.section.length / ev.section.thickness / lim.min_length_over_thickness,
      1.0 - ev.translational_frequency / lim.min_translational_frequency,
  };
}

namespace {
constexpr std::size_t kConstraintCount = 6;

// The optimisation problem on variables scaled to [0, 1] between the bounds, with a cache so that
// the objective and the constraints at one point cost a single model evaluation.
class ScaledProblem {
 public:
  ScaledProblem(const Mechanism& mechanism, const ModelParameters& parameters, const DesignConfig& config,
                bool finite_difference_gradients)
      : mechanism_(mechanism), parameters_(parameters), config_(config), gradients_(finite_difference_gradients) {}

  HingeSection section(const std::vector<double>& u) const {
    const HingeSection& lo = config_.limits.lower_bound;
    const HingeSection& hi = config_.limits.upper_bound;
    return {lo.length + u[0] * (hi.length - lo.length), lo.width + u[1] * (hi.width - lo.width),
            lo.thickness + u[2] * (hi.thickness - lo.thickness)};
  }

  std::vector<double> scaled(const HingeSection& s) const {
    const HingeSection& lo = config_.limits.lower_bound;
    const HingeSection& hi = config_.limits.upper_bound;
    return {(s.length - lo.length) / (hi.length - lo.length), (s.width - lo.width) / (hi.width - lo.width),
            (s.thickness - lo.thickness) / (hi.thickness - lo.thickness)};
  }

  // Objective (frequency / reference) and the normalised constraints at u.
  const std::vector<double>& values(const std::vector<double>& u) {
    auto it = cache_.find(u);
    if (it != cache_.end()) {
      return it->second;
    }
    if (cache_.size() > 64) {
      cache_.clear();
    }
    ++evaluations_;
    ModelParameters p = parameters_;
    p.section = section(u);
    const DesignEvaluation ev = evaluateDesign(mechanism_, p, config_);
    std::vector<double> out{ev.translational_frequency / reference_frequency_};
    const std::vector<double> g = normalisedConstraints(ev, config_);
    out.insert(out.end(), g.begin(), g.end());
    return cache_.emplace(u, out).first->second;
  }

  // Central-difference gradient of value 'index' (0 = objective), one-sided at the bounds.
  void gradient(const std::vector<double>& u, std::size_t index, double* grad) {
    constexpr double kStep = 1e-5;
    for (std::size_t i = 0; i < u.size(); ++i) {
      std::vector<double> up = u, down = u;
      up[i] = std::min(1.0, u[i] + kStep);
      down[i] = std::max(0.0, u[i] - kStep);
      grad[i] = (values(up)[index] - values(down)[index]) / (up[i] - down[i]);
    }
  }

  double call(unsigned n, const double* x, double* grad, std::size_t index) {
    const std::vector<double> u(x, x + n);
    const double value = values(u)[index];
    if (grad) {
      gradient(u, index, grad);
    }
    return value;
  }

  void setReferenceFrequency(double f) { reference_frequency_ = f > 0.0 ? f : 1.0; }
  int evaluations() const { return evaluations_; }
  bool gradients() const { return gradients_; }

 private:
  const Mechanism& mechanism_;
  ModelParameters parameters_;
  DesignConfig config_;
  bool gradients_;
  double reference_frequency_ = 1.0;
  int evaluations_ = 0;
  std::map<std::vector<double>, std::vector<double>> cache_;
};

struct ConstraintHandle {
  ScaledProblem* problem;
  std::size_t index;
};

double objectiveThunk(unsigned n, const double* x, double* grad, void* data) {
  return static_cast<ScaledProblem*>(data)->call(n, x, grad, 0);
}

double constraintThunk(unsigned n, const double* x, double* grad, void* data) {
  const ConstraintHandle* h = static_cast<ConstraintHandle*>(data);
  return h->problem->call(n, x, grad, h->index);
}

void validateBounds(const DesignLimits& lim) {
  lim.lower_bound.validate();
  lim.upper_bound.validate();
  if (!(lim.lower_bound.length < lim.upper_bound.length) || !(lim.lower_bound.width < lim.upper_bound.width) ||
      !(lim.lower_bound.thickness < lim.upper_bound.thickness)) {
    throw std::invalid_argument("every lower bound must be below its upper bound");
  }
}
}  // namespace

OptimizationResult optimizeDesign(const Mechanism& mechanism, const ModelParameters& parameters,
                                  const DesignConfig& config, const OptimizerConfig& optimizer) {
  validateLimits(config);
  validateBounds(config.limits);
  parameters.material.validate();
  if (optimizer.start_points.empty()) {
    throw std::invalid_argument("no start points");
  }
  if (optimizer.start_points.size() > kMaxStartPoints) {
    throw std::invalid_argument("start_points: " + std::to_string(optimizer.start_points.size()) +
                                " given, at most " + std::to_string(kMaxStartPoints));
  }
  if (!std::isfinite(optimizer.time_budget) || !(optimizer.time_budget > 0.0)) {
    throw std::invalid_argument("time_budget must be finite and > 0 s");
  }
  using Clock = std::chrono::steady_clock;
  const Clock::time_point started = Clock::now();
  const nlopt_algorithm algorithm = nlopt_algorithm_from_string(optimizer.algorithm.c_str());
  if (algorithm != NLOPT_LN_COBYLA && algorithm != NLOPT_LD_SLSQP && algorithm != NLOPT_LD_MMA &&
      algorithm != NLOPT_LD_CCSAQ) {
    throw std::invalid_argument("algorithm '" + optimizer.algorithm +
                                "' is not one of LN_COBYLA, LD_SLSQP, LD_MMA, LD_CCSAQ (inequality-constrained)");
  }
  const bool gradient_based = optimizer.algorithm.rfind("LD_", 0) == 0;
  if (!(optimizer.relative_tolerance > 0.0) || optimizer.max_evaluations <= 0) {
    throw std::invalid_argument("relative_tolerance must be > 0 and max_evaluations > 0");
  }

  OptimizationResult result;
  result.algorithm = optimizer.algorithm;
  double best_frequency = -1.0;
  for (const HingeSection& start : optimizer.start_points) {
    start.validate();
    const double remaining = optimizer.time_budget - std::chrono::duration<double>(Clock::now() - started).count();
    if (remaining <= 0.0) {
      result.budget_exhausted = true;
      result.skipped_start_points = static_cast<int>(optimizer.start_points.size() - result.runs.size());
      break;
    }
    ScaledProblem problem(mechanism, parameters, config, gradient_based);
    std::vector<double> u = problem.scaled(start);
    for (double v : u) {
      if (v < -1e-9 || v > 1.0 + 1e-9) {
        throw std::invalid_argument("a start point lies outside the bounds");
      }
    }
    for (double& v : u) {
      v = std::clamp(v, 0.0, 1.0);
    }
    {
      ModelParameters p = parameters;
      p.section = start;
      problem.setReferenceFrequency(evaluateDesign(mechanism, p, config).translational_frequency);
    }

    nlopt::opt opt(static_cast<nlopt::algorithm>(algorithm), 3);
    opt.set_lower_bounds(std::vector<double>(3, 0.0));
    opt.set_upper_bounds(std::vector<double>(3, 1.0));
    opt.set_max_objective(objectiveThunk, &problem);
    std::vector<ConstraintHandle> handles;
    handles.reserve(kConstraintCount);
    for (std::size_t c = 0; c < kConstraintCount; ++c) {
      handles.push_back({&problem, c + 1});
    }
    for (ConstraintHandle& h : handles) {
      opt.add_inequality_constraint(constraintThunk, &h, optimizer.constraint_tolerance);
    }
    opt.set_xtol_rel(optimizer.relative_tolerance);
    opt.set_xtol_abs(std::vector<double>(3, optimizer.relative_tolerance));
    opt.set_ftol_rel(optimizer.relative_tolerance * 1e-2);
    opt.set_maxeval(optimizer.max_evaluations);
    opt.set_maxtime(remaining);
    if (algorithm == NLOPT_LN_COBYLA) {
      opt.set_initial_step(std::vector<double>(3, 0.05));
    }

    OptimizationRun run;
    run.start = start;
    double value = 0.0;
    // nlopt::opt::optimize throws for the codes < 0: map each exception back to its code.
    int status = NLOPT_FAILURE;
    std::string detail;
    try {
      status = opt.optimize(u, value);
    } catch (const nlopt::roundoff_limited&) {
      status = NLOPT_ROUNDOFF_LIMITED;
    } catch (const nlopt::forced_stop&) {
      status = NLOPT_FORCED_STOP;
    } catch (const std::bad_alloc&) {
      status = NLOPT_OUT_OF_MEMORY;
    } catch (const std::invalid_argument& e) {
      status = NLOPT_INVALID_ARGS;
      detail = e.what();
    } catch (const std::exception& e) {
      status = NLOPT_FAILURE;
      detail = e.what();
    }
    const NloptOutcome outcome = nloptOutcome(status, detail);
    run.status = outcome.reason;
    run.failed = outcome.failed;
    result.budget_exhausted = result.budget_exhausted || outcome.out_of_time;
    run.optimum = problem.section(u);
    ModelParameters p = parameters;
    p.section = run.optimum;
    run.evaluation = evaluateDesign(mechanism, p, config);
    run.evaluations = problem.evaluations();
    run.converged =
        status > 0 && status != NLOPT_MAXEVAL_REACHED && status != NLOPT_MAXTIME_REACHED && run.evaluation.feasible;

    const std::vector<double> g = normalisedConstraints(run.evaluation, config);
    for (std::size_t c = 0; c < kConstraintCount; ++c) {
      if (g[c] > -optimizer.active_tolerance) {
        run.evaluation.constraints[c].active = true;
        run.active_constraints.push_back(run.evaluation.constraints[c].name);
      }
    }
    for (std::size_t i = 0; i < 3; ++i) {
      const std::size_t lower = kConstraintCount + 2 * i, upper = lower + 1;  // bound entries follow
      if (u[i] < optimizer.active_tolerance) {
        run.evaluation.constraints[lower].active = true;
        run.active_constraints.push_back(run.evaluation.constraints[lower].name);
      }
      if (u[i] > 1.0 - optimizer.active_tolerance) {
        run.evaluation.constraints[upper].active = true;
        run.active_constraints.push_back(run.evaluation.constraints[upper].name);
      }
    }
    result.total_evaluations += run.evaluations;
    if (!run.failed && run.evaluation.feasible && run.evaluation.translational_frequency > best_frequency) {
      best_frequency = run.evaluation.translational_frequency;
      result.best = static_cast<int>(result.runs.size());
    }
    result.runs.push_back(run);
  }
  return result;
}

}  // namespace xystage_model
