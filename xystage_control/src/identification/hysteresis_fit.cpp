#include "xystage_control/identification/hysteresis_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <nlopt.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>

#include "xystage_params/config_error.h"

namespace xystage_control::identification {

using hysteresis::forwardOperator;
using hysteresis::HysteresisModel;
using hysteresis::loopWidth;
using hysteresis::PlaySum;

namespace {

const char* const kAxisName[2] = {"x", "y"};

/// The NNLS objective on the normal equations: f(x) = x' G x - 2 h' x (the constant b' b left out).
struct Quadratic {
  Eigen::MatrixXd g;
  Eigen::VectorXd h;
};

double objective(unsigned n, const double* x, double* grad, void* data) {
  const Quadratic& q = *static_cast<const Quadratic*>(data);
  const Eigen::Map<const Eigen::VectorXd> xv(x, n);
  const Eigen::VectorXd gx = q.g * xv;
  if (grad != nullptr) Eigen::Map<Eigen::VectorXd>(grad, n) = 2.0 * (gx - q.h);
  return xv.dot(gx) - 2.0 * q.h.dot(xv);
}

}  // namespace

xystage_driver::DiscreteStateSpace unitDcGainDynamics(const xystage_driver::TransferFunction& plant,
                                                      double sample_period) {
  const xystage_driver::DiscreteStateSpace d = xystage_driver::DiscreteStateSpace::zeroOrderHold(plant, sample_period);
  const double g = d.dcGain();
  if (!(std::isfinite(g) && std::abs(g) > 0.0))
    throw std::invalid_argument("hysteresis fit: the plant's DC gain is 0 or not finite");
  return xystage_driver::DiscreteStateSpace(d.a(), d.b(), d.c() / g, d.d() / g);
}

/// The non-negative least squares of the model's gain and weights on the regressors `a` (a column per operator:
/// u, then each play) against `b`, the offset free: fills fit->model's gain, weights and offset, the solver and its
/// KKT violation.
void solveWeights(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const HysteresisFitOptions& options,
                  HysteresisFit* out) {
  HysteresisFit& fit = *out;
  HysteresisModel& m = fit.model;
  const int p = options.plays + 1;
  const double rows = static_cast<double>(a.rows());
  // Centre (the offset is free) and scale the columns (the plays are strongly correlated: L-BFGS needs the help).
  const Eigen::RowVectorXd mean_a = a.colwise().mean();
  const double mean_b = b.mean();
  Eigen::MatrixXd ac = a.rowwise() - mean_a;
  const Eigen::VectorXd bc = b.array() - mean_b;
  Eigen::VectorXd scale(p);
  for (int j = 0; j < p; ++j) {
    const double s = ac.col(j).norm() / std::sqrt(rows);
    scale(j) = s > 0.0 ? s : 1.0;
    ac.col(j) /= scale(j);
  }
  Quadratic q{ac.transpose() * ac / rows, ac.transpose() * bc / rows};

  // Bounds: a0 >= min_gain, w_j >= 0 (in scaled variables). Start: the unconstrained solution clipped.
  std::vector<double> lower(p, 0.0), x(p);
  lower[0] = options.min_gain * scale(0);
  const Eigen::VectorXd unconstrained = q.g.ldlt().solve(q.h);
  for (int j = 0; j < p; ++j) x[j] = std::max(lower[j], std::isfinite(unconstrained(j)) ? unconstrained(j) : 0.0);
  const auto minimise = [&](nlopt_algorithm algorithm, std::vector<double>& at) {
    nlopt_opt opt = nlopt_create(algorithm, p);
    nlopt_set_min_objective(opt, objective, &q);
    nlopt_set_lower_bounds(opt, lower.data());
    nlopt_set_ftol_rel(opt, 1e-15);
    nlopt_set_xtol_rel(opt, 1e-12);
    nlopt_set_maxeval(opt, 20000);
    double value = 0.0;
    const nlopt_result result = nlopt_optimize(opt, at.data(), &value);
    nlopt_destroy(opt);
    return result;
  };
  const std::vector<double> start = x;
  const nlopt_result result = minimise(NLOPT_LD_LBFGS, x);
  fit.solver = std::string("NLopt LD_LBFGS (bound-constrained NNLS), ") + nlopt_result_to_string(result);
  if (result < 0) {
    // L-BFGS's line search gives up on some noisy runs (the objective is flat to rounding near its minimum): retry
    // with MMA from the same start, and failing that keep the better of L-BFGS's last point and the start (the
    // clipped least-squares solution; both feasible). The solver string says which.
    std::vector<double> retry = start;
    const nlopt_result second = minimise(NLOPT_LD_MMA, retry);
    const auto f = [&](const std::vector<double>& at) {
      bool finite = true;
      for (double v : at) finite = finite && std::isfinite(v);
      return finite ? objective(p, at.data(), nullptr, &q) : std::numeric_limits<double>::infinity();
    };
    if (second >= 0 && f(retry) <= std::min(f(x), f(start))) {
      x = retry;
      fit.solver = std::string("NLopt LD_LBFGS failed (") + nlopt_result_to_string(result) +
                   "); retried with LD_MMA from the same start: " + nlopt_result_to_string(second);
    } else if (f(x) <= f(start)) {
      fit.solver = std::string("NLopt LD_LBFGS failed (") + nlopt_result_to_string(result) + "), LD_MMA " +
                   nlopt_result_to_string(second) + ": kept L-BFGS's last point, below the start";
    } else {
      x = start;
      fit.solver = std::string("NLopt LD_LBFGS failed (") + nlopt_result_to_string(result) + "), LD_MMA " +
                   nlopt_result_to_string(second) + ": kept the start, the least-squares solution clipped to the bounds";
    }
  }
  // KKT: gradient ~0 where a variable is free, >= 0 where it sits on its bound (relative to the largest |h|).
  const Eigen::VectorXd xv = Eigen::Map<Eigen::VectorXd>(x.data(), p);
  const Eigen::VectorXd grad = 2.0 * (q.g * xv - q.h);
  const double ref = std::max(1e-300, 2.0 * q.h.cwiseAbs().maxCoeff());
  for (int j = 0; j < p; ++j) {
    const bool on_bound = x[j] <= lower[j] * (1 + 1e-12) + 1e-14;
    fit.kkt_violation = std::max(fit.kkt_violation, (on_bound ? std::max(0.0, -grad(j)) : std::abs(grad(j))) / ref);
  }
  m.gain = std::max(options.min_gain, x[0] / scale(0));
  double offset = mean_b - m.gain * mean_a(0);
  for (int j = 0; j < options.plays; ++j) {
    m.weights[j] = std::max(0.0, x[j + 1] / scale(j + 1));
    offset -= m.weights[j] * mean_a(j + 1);
  }
  m.offset = offset;
}

/// The fit's residual against v and the loop widths measured and predicted (v against the model's output, through
/// `dynamics` when given), on every fitted sample from `start`.
void measureFit(const std::vector<double>& u, const std::vector<double>& v, std::size_t n, std::size_t start,
                const xystage_driver::DiscreteStateSpace* dynamics, HysteresisFit* result) {
  HysteresisFit& fit = *result;
  const HysteresisModel& m = fit.model;
  PlaySum model = forwardOperator(m);
  model.settle(u[0]);
  std::vector<double> out(n);
  for (std::size_t k = 0; k < n; ++k) out[k] = model.apply(u[k]);
  if (dynamics != nullptr) {
    xystage_driver::DiscreteStateSpace d = *dynamics;
    d.setSteadyState(out[0]);
    for (std::size_t k = 0; k < n; ++k) out[k] = d.step(out[k]);
  }
  double sum = 0.0;
  for (std::size_t k = start; k < n; ++k) {
    const double e = v[k] - out[k];
    sum += e * e;
    fit.max_residual = std::max(fit.max_residual, std::abs(e));
  }
  fit.rms_residual = std::sqrt(sum / static_cast<double>(n - start));
  fit.loop_width_before = loopWidth(u, v, start);
  fit.predicted_loop_width_after = loopWidth(out, v, start);
}

HysteresisFit fitHysteresis(const std::vector<double>& u, const std::vector<double>& v, std::size_t first,
                            const HysteresisFitOptions& options, const xystage_driver::DiscreteStateSpace* dynamics) {
  if (dynamics != nullptr && !(std::abs(dynamics->dcGain() - 1.0) < 1e-6))
    throw std::invalid_argument("hysteresis fit: the dynamics must have a DC gain of 1 (unitDcGainDynamics)");
  const std::size_t n = std::min(u.size(), v.size());
  if (options.plays < 1 || options.plays > PlaySum::kMaxPlays)
    throw std::invalid_argument("hysteresis fit: plays must be 1.." + std::to_string(PlaySum::kMaxPlays));
  if (n < first + 100) throw std::invalid_argument("hysteresis fit: fewer than 100 samples after the transient");
  const auto [lo, hi] = std::minmax_element(u.begin() + first, u.begin() + n);
  const double range = *hi - *lo;
  if (!(range > 0.0)) throw std::invalid_argument("hysteresis fit: the input does not move");
  // From here on the input has been at both ends of its range (the transient included): every play's state is the
  // data's, not its unknown start.
  bool seen_lo = false, seen_hi = false;
  std::size_t start = n;
  for (std::size_t k = 0; k < n; ++k) {
    seen_lo |= u[k] <= *lo + 1e-9 * range;
    seen_hi |= u[k] >= *hi - 1e-9 * range;
    if (seen_lo && seen_hi) {
      start = std::max(k, first);
      break;
    }
  }
  if (n < start + 100)
    throw std::invalid_argument(
        "hysteresis fit: fewer than 100 samples after the input has swept its range once "
        "(record at least 1.5 periods after the transient)");

  HysteresisFit fit;
  HysteresisModel& m = fit.model;
  m.input_min = *lo;
  m.input_max = *hi;
  for (int j = 1; j <= options.plays; ++j) m.thresholds.push_back(j * range / (2.0 * (options.plays + 1)));
  m.weights.assign(m.thresholds.size(), 0.0);

  // Regressors [u, F_1[u], ..., F_n[u]] on a stride of the fitted samples, plays run over every sample.
  const int p = options.plays + 1;
  const std::size_t stride = std::max<std::size_t>(1, (n - start + options.max_rows - 1) / options.max_rows);
  std::vector<PlaySum> single;  // one unit-weight play per threshold: its output is the play's state
  for (int j = 0; j < options.plays; ++j)
    single.emplace_back(0.0, std::vector<double>{m.thresholds[j]}, std::vector<double>{1.0}, 0.0, 0.0);
  for (PlaySum& s : single) s.settle(u[0]);
  // With dynamics, one copy of D per regressor, at rest at the regressor's first value (the offset passes D
  // unchanged: DC gain 1).
  std::vector<xystage_driver::DiscreteStateSpace> filters;
  if (dynamics != nullptr) filters.assign(p, *dynamics);
  std::vector<std::size_t> rows;
  for (std::size_t k = start; k < n; k += stride) rows.push_back(k);
  Eigen::MatrixXd a(rows.size(), p);
  Eigen::VectorXd b(rows.size());
  std::size_t next = 0;
  for (std::size_t k = 0; k < n && next < rows.size(); ++k) {
    double f[PlaySum::kMaxPlays + 1];
    f[0] = u[k];
    for (int j = 0; j < options.plays; ++j) f[j + 1] = single[j].apply(u[k]);
    if (dynamics != nullptr) {
      for (int j = 0; j < p; ++j) {
        if (k == 0) filters[j].setSteadyState(f[j]);
        f[j] = filters[j].step(f[j]);
      }
    }
    if (k != rows[next]) continue;
    for (int j = 0; j < p; ++j) a(next, j) = f[j];
    b(next) = v[k];
    ++next;
  }
  fit.through_dynamics = dynamics != nullptr;
  fit.first_sample = start;
  fit.rows = rows.size();

  solveWeights(a, b, options, &fit);
  measureFit(u, v, n, start, dynamics, &fit);
  return fit;
}

HysteresisFit fitHysteresisRun(const RunRecord& run, double dc_gain, const HysteresisFitOptions& options) {
  if (run.closed_loop) throw std::invalid_argument(run.name + ": a hysteresis fit needs an OPEN-loop run");
  if (!(std::abs(dc_gain) > 0.0)) throw std::invalid_argument("hysteresis fit: the plant's DC gain is 0");
  const int a = run.excited_axis;
  const std::size_t n = run.u[a].size();
  if (n < 2) throw std::invalid_argument(run.name + ": too few samples");
  std::vector<double> u(run.u[a].begin(), run.u[a].end() - 1), v(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) v[k] = run.y[a][k + 1] / dc_gain;
  const std::size_t first = static_cast<std::size_t>(run.excitation.transient_periods) * run.excitation.periodSamples();
  HysteresisFit fit = fitHysteresis(u, v, first, options);
  fit.model.plant_dc_gain = std::abs(dc_gain);
  return fit;
}

HysteresisFit fitHysteresisRun(const RunRecord& run, const xystage_driver::TransferFunction& plant,
                               const HysteresisFitOptions& options) {
  if (run.closed_loop) throw std::invalid_argument(run.name + ": a hysteresis fit needs an OPEN-loop run");
  if (!(run.excitation.sample_period > 0.0)) throw std::invalid_argument(run.name + ": no sample period");
  // D at the run's own sample period: it must step as the recorded samples do (the plant file's period is the
  // controller's, normally the same).
  const xystage_driver::DiscreteStateSpace d = unitDcGainDynamics(plant, run.excitation.sample_period);
  const double g = plant.dcGain();
  if (!(std::abs(g) > 0.0)) throw std::invalid_argument("hysteresis fit: the plant's DC gain is 0");
  const int a = run.excited_axis;
  std::vector<double> v(run.y[a].size());
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = run.y[a][k] / g;
  const std::size_t first = static_cast<std::size_t>(run.excitation.transient_periods) * run.excitation.periodSamples();
  HysteresisFit fit = fitHysteresis(run.u[a], v, first, options, &d);
  fit.model.plant_dc_gain = std::abs(g);
  return fit;
}

HysteresisFits fitHysteresisRuns(const std::vector<RunRecord>& runs,
                                 const std::array<xystage_driver::TransferFunction, 2>& plants,
                                 const HysteresisFitOptions& options) {
  HysteresisFits out;
  std::array<bool, 2> seen{false, false};
  for (const RunRecord& run : runs) {
    const int a = run.excited_axis;
    if (a != 0 && a != 1) throw std::invalid_argument(run.name + ": excited_axis must be x or y");
    if (seen[a])
      throw std::invalid_argument(run.name + ": a second triangle run of the " + kAxisName[a] + " axis (after " +
                                  out.sources[a] + "); keep one per axis");
    seen[a] = true;
    out.sources[a] = run.name;
    try {
      out.fits[a] = fitHysteresisRun(run, plants[a], options);
    } catch (const std::exception& e) {  // NLopt's failure, or a run that cannot give a model: this axis only
      out.failures[a] = e.what();
    }
  }
  return out;
}

RunRecord throughHysteresis(const RunRecord& run, const std::array<std::optional<HysteresisModel>, 2>& models) {
  RunRecord out = run;
  for (int a = 0; a < 2; ++a) {
    if (!models[a] || run.u[a].empty()) continue;
    PlaySum h = forwardOperator(*models[a]);
    std::vector<double>& u = out.u[a];
    h.settle(u.front());
    for (double& sample : u) sample = h.apply(sample);
  }
  // Open loop the reference of the estimate is the excited input itself: it is now v, not u.
  return out;
}

std::array<double, 2> majorLoopRange(const HysteresisModel& model) {
  PlaySum f = forwardOperator(model);
  f.settle(model.input_min);
  f.apply(model.input_max);
  const double lo = f.apply(model.input_min);
  return {lo, f.apply(model.input_max)};
}

}  // namespace xystage_control::identification
