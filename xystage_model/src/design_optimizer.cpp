// The optimisation of (l, b, t) of Sec. IV.A: maximise the translational natural frequency under the design
// checks with NLopt (the paper used MATLAB's fmincon), from every start point within a time budget.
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
}  // namespace

OptimizationResult optimizeDesign(const Mechanism& mechanism, const ModelParameters& parameters,
                                  const DesignConfig& config, const OptimizerConfig& optimizer) {
  config.validate();
  parameters.material.validate();
  optimizer.validate();
  using Clock = std::chrono::steady_clock;
  const Clock::time_point started = Clock::now();
  const nlopt_algorithm algorithm = nlopt_algorithm_from_string(optimizer.algorithm.c_str());
  const bool gradient_based = optimizer.algorithm.rfind("LD_", 0) == 0;

  OptimizationResult result;
  result.algorithm = optimizer.algorithm;
  double best_frequency = -1.0;
  for (const HingeSection& start : optimizer.start_points) {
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
