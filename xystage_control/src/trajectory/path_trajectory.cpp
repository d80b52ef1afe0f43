// PATH goals and the checks every sampled path (PATH, RASTER) passes: path_trajectory.h.
#include "xystage_control/trajectory/path_trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "xystage_control/control/path_inversion.h"

namespace xystage_control {
namespace {

const char* kAxisName[2] = {"x", "y"};

std::string format(const char* fmt, double a) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), fmt, a);
  return buffer;
}

std::nullptr_t refuse(std::string* why_not, PathRefusal* refusal, PathRefusal kind, const std::string& reason) {
  if (why_not != nullptr) *why_not = reason;
  if (refusal != nullptr) *refusal = kind;
  return nullptr;
}

std::string capText(const TrajectorySettings& s) {
  const std::size_t cap = samplesFor(s.max_duration, s.sample_period);
  return "the cap of " + std::to_string(cap) + " samples (max_duration " + format("%g s", s.max_duration) +
         format(" at %g Hz; the loop's copy of such a move takes ", 1.0 / s.sample_period) +
         format("%.0f MB)", moveBytes(cap) / 1e6);
}

}  // namespace

ClampedCubicSpline::ClampedCubicSpline(std::vector<double> t, std::vector<double> v)
    : t_(std::move(t)), v_(std::move(v)), m_(t_.size(), 0.0) {
  const std::size_t n = t_.size();
  if (n < 2) return;
  // Tridiagonal system for the knots' second derivatives (Thomas algorithm); zero slope at both ends.
  std::vector<double> diag(n), upper(n), rhs(n);
  auto h = [&](std::size_t i) { return t_[i + 1] - t_[i]; };
  auto slope = [&](std::size_t i) { return (v_[i + 1] - v_[i]) / h(i); };
  diag[0] = 2.0 * h(0);
  upper[0] = h(0);
  rhs[0] = 6.0 * slope(0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double lower = h(i - 1);
    diag[i] = 2.0 * (h(i - 1) + h(i));
    upper[i] = h(i);
    rhs[i] = 6.0 * (slope(i) - slope(i - 1));
    const double w = lower / diag[i - 1];
    diag[i] -= w * upper[i - 1];
    rhs[i] -= w * rhs[i - 1];
  }
  const double lower = h(n - 2);
  diag[n - 1] = 2.0 * h(n - 2);
  rhs[n - 1] = -6.0 * slope(n - 2);
  const double w = lower / diag[n - 2];
  diag[n - 1] -= w * upper[n - 2];
  rhs[n - 1] -= w * rhs[n - 2];
  m_[n - 1] = rhs[n - 1] / diag[n - 1];
  for (std::size_t i = n - 1; i-- > 0;) m_[i] = (rhs[i] - upper[i] * m_[i + 1]) / diag[i];
}

std::size_t ClampedCubicSpline::segment(double t) const {
  if (t_.size() < 2) return 0;
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t i = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
  return std::min(i, t_.size() - 2);
}

double ClampedCubicSpline::operator()(double t) const {
  if (t_.size() < 2) return v_.empty() ? 0.0 : v_[0];
  const std::size_t i = segment(t);
  const double h = t_[i + 1] - t_[i];
  const double a = (t_[i + 1] - t) / h, b = (t - t_[i]) / h;
  return a * v_[i] + b * v_[i + 1] + ((a * a * a - a) * m_[i] + (b * b * b - b) * m_[i + 1]) * h * h / 6.0;
}

std::string SampledPath::where(std::size_t k) const {
  const double t = static_cast<double>(k) * sample_period;
  if (user_time.empty()) return "sample " + std::to_string(k) + format(" (t = %g s)", t);
  const double absolute = user_time.front() + t;
  const auto it = std::upper_bound(user_time.begin(), user_time.end(), absolute);
  const std::size_t i = it == user_time.begin() ? 0 : static_cast<std::size_t>(it - user_time.begin()) - 1;
  if (i + 1 >= user_time.size() || user_time[i] == absolute) return "sample " + std::to_string(i) + format(" (t = %g s)", absolute);
  return format("t = %g s, between samples ", absolute) + std::to_string(i) + " and " + std::to_string(i + 1);
}

std::shared_ptr<PreparedTrajectory> buildPath(const TrajectorySettings& s, const std::array<InverseModel, 2>& inverse,
                                              const TrajectoryRequest& r, const AxisArray& from, std::string* why_not) {
  const double ts = s.sample_period;
  const std::array<const std::vector<double>*, 2> values{&r.path_x, &r.path_y};
  const char* names[2] = {"path_x", "path_y"};
  const bool moving[2] = {(r.axes & kAxisMaskX) != 0, (r.axes & kAxisMaskY) != 0};
  std::size_t n = 0;
  for (int a = 0; a < 2; ++a) {
    if (!moving[a] && !values[a]->empty()) {
      return refuse(why_not, nullptr, PathRefusal::kNone,
                    std::string(names[a]) + " is given but axes (" + std::to_string(r.axes) + ") does not move " +
                        kAxisName[a] + ": leave it empty or add the axis");
    }
    if (moving[a]) n = std::max(n, values[a]->size());
  }
  const bool timed = !r.path_time.empty();
  if (n < (timed ? 2u : 1u)) {
    return refuse(why_not, nullptr, PathRefusal::kNone,
                  std::string("PATH needs at least ") + (timed ? "two samples in path_time and " : "one sample in ") +
                      "path_x / path_y of every moving axis");
  }
  for (int a = 0; a < 2; ++a) {
    if (moving[a] && values[a]->size() != n) {
      return refuse(why_not, nullptr, PathRefusal::kNone,
                    std::string(names[a]) + " has " + std::to_string(values[a]->size()) + " samples, " +
                        names[1 - a] + " has " + std::to_string(n) + ": one value per sample on each moving axis");
    }
  }
  if (timed && r.path_time.size() != n) {
    return refuse(why_not, nullptr, PathRefusal::kNone,
                  "path_time has " + std::to_string(r.path_time.size()) + " samples, the positions " +
                      std::to_string(n) + ": one time per sample (or path_time empty for samples at " +
                      format("%g s)", ts));
  }
  const std::size_t cap = samplesFor(s.max_duration, ts);
  if (n > cap) {
    return refuse(why_not, nullptr, PathRefusal::kLength,
                  "the path has " + std::to_string(n) + " samples; sample " + std::to_string(cap) +
                      " is the first beyond " + capText(s));
  }
  for (int a = 0; a < 2; ++a) {
    if (!moving[a]) continue;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite((*values[a])[i])) {
        return refuse(why_not, nullptr, PathRefusal::kNone,
                      std::string(names[a]) + "[" + std::to_string(i) + "] (sample " + std::to_string(i) +
                          ") is not a finite number");
      }
    }
  }
  SampledPath path;
  path.sample_period = ts;
  if (!timed) {
    for (int a = 0; a < 2; ++a) {
      if (moving[a]) path.reference[a] = *values[a];
    }
  } else {
    const std::vector<double>& time = r.path_time;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(time[i])) {
        return refuse(why_not, nullptr, PathRefusal::kNone,
                      "path_time[" + std::to_string(i) + "] (sample " + std::to_string(i) + ") is not a finite number");
      }
      if (i > 0 && !(time[i] > time[i - 1])) {
        return refuse(why_not, nullptr, PathRefusal::kNone,
                      "path_time[" + std::to_string(i) + format("] = %.9g s", time[i]) + " (sample " +
                          std::to_string(i) + ") is not after path_time[" + std::to_string(i - 1) +
                          format("] = %.9g s: times must strictly increase", time[i - 1]));
      }
      if (time[i] - time[0] > s.max_duration - s.path_preview - s.path_postview) {
        return refuse(why_not, nullptr, PathRefusal::kLength,
                      "path_time[" + std::to_string(i) + format("] = %g s", time[i]) + " (sample " +
                          std::to_string(i) + format(") puts the path at %g s", time[i] - time[0]) +
                          ", beyond " + capText(s) + " less the preview and post-view");
      }
    }
    const double duration = time.back() - time.front();
    const std::size_t grid = static_cast<std::size_t>(std::ceil(duration / ts - 1e-9)) + 1;
    path.user_time = time;
    for (int a = 0; a < 2; ++a) {
      if (!moving[a]) continue;
      const ClampedCubicSpline spline(time, *values[a]);
      path.reference[a].resize(grid);
      for (std::size_t k = 0; k < grid; ++k)
        path.reference[a][k] = spline(std::min(time.front() + k * ts, time.back()));
    }
  }
  auto t = std::make_shared<PreparedTrajectory>();
  t->shape = Shape::kPath;
  return finishSampledPath(s, inverse, r, from, path, std::move(t), why_not);
}

std::shared_ptr<PreparedTrajectory> finishSampledPath(const TrajectorySettings& s,
                                                      const std::array<InverseModel, 2>& inverse,
                                                      const TrajectoryRequest& r, const AxisArray& from,
                                                      const SampledPath& path, std::shared_ptr<PreparedTrajectory> t,
                                                      std::string* why_not, PathRefusal* refusal) {
  const double ts = s.sample_period;
  if (refusal != nullptr) *refusal = PathRefusal::kNone;
  const ControllerMode mode = static_cast<ControllerMode>(r.mode);
  t->mode = {mode, mode};
  t->moving = {(r.axes & kAxisMaskX) != 0, (r.axes & kAxisMaskY) != 0};
  t->dc_gain = {inverse[0].dcGain(), inverse[1].dcGain()};
  const std::size_t n = path.reference[t->moving[0] ? 0 : 1].size();
  const std::size_t pre = samplesFor(s.path_preview, ts), post = samplesFor(s.path_postview, ts);
  const std::size_t cap = samplesFor(s.max_duration, ts);
  if (n + pre + post > cap) {
    return refuse(why_not, refusal, PathRefusal::kLength,
                  "the path takes " + std::to_string(n) + " samples (" + format("%g s", n * ts) +
                      ") plus preview and post-view; " + path.where(cap - pre - post) + " is the first beyond " +
                      capText(s));
  }
  if (!(r.path_settling_time >= 0.0) || !std::isfinite(r.path_settling_time) ||
      samplesFor(r.path_settling_time, ts) >= n) {
    return refuse(why_not, refusal, PathRefusal::kNone,
                  format("path_settling_time %g s", r.path_settling_time) +
                      format(" must be >= 0 and shorter than the path (%g s), or nothing is left to measure", n * ts));
  }
  for (int a = 0; a < 2; ++a) {
    if (!t->moving[a]) continue;
    const std::vector<double>& p = path.reference[a];
    const char* field = path.field[a];
    for (std::size_t k = 0; k < n; ++k) {
      if (p[k] < s.travel_min[a] || p[k] > s.travel_max[a]) {
        return refuse(why_not, refusal, PathRefusal::kTravel,
                      std::string(field) + ": " + kAxisName[a] + format(" reaches %.4g um", p[k] * 1e6) + " at " +
                          path.where(k) + format(", outside the travel %.4g", s.travel_min[a] * 1e6) +
                          format(" .. %.4g um", s.travel_max[a] * 1e6));
      }
    }
    for (std::size_t k = 0; k + 1 < n; ++k) {
      const double v = (p[k + 1] - p[k]) / ts;
      if (std::abs(v) > s.path_max_speed) {
        return refuse(why_not, refusal, PathRefusal::kSpeed,
                      std::string(field) + ": " + kAxisName[a] + format(" moves at %.4g mm/s", v * 1e3) + " at " +
                          path.where(k) + format(", above path_max_speed %.4g mm/s", s.path_max_speed * 1e3));
      }
    }
    for (std::size_t k = 1; k + 1 < n; ++k) {
      const double acc = (p[k + 1] - 2.0 * p[k] + p[k - 1]) / (ts * ts);
      if (std::abs(acc) > s.path_max_acceleration) {
        return refuse(why_not, refusal, PathRefusal::kAcceleration,
                      std::string(field) + ": " + kAxisName[a] + format(" accelerates at %.4g m/s^2", acc) + " at " +
                          path.where(k) + format(", above path_max_acceleration %.4g m/s^2", s.path_max_acceleration));
      }
    }
  }
  // The trajectory proper: preview rest, path, post-view rest; then its non-causal inverse.
  PathInversionSettings inversion;
  inversion.max_harmonic_frequency = s.max_harmonic_frequency;
  for (int a = 0; a < 2; ++a) {
    if (!t->moving[a]) continue;
    const std::vector<double>& p = path.reference[a];
    std::vector<double>& ref = t->reference[a];
    ref.reserve(pre + n + post);
    ref.assign(pre, p.front());
    ref.insert(ref.end(), p.begin(), p.end());
    ref.insert(ref.end(), post, p.back());
    t->feedforward[a] = invertPath(inverse[a], ref, ts, inversion);
    t->first_point[a] = ref.front();
    const double lo = s.voltage_min[a] + s.voltage_headroom, hi = s.voltage_max[a] - s.voltage_headroom;
    const auto [vlo, vhi] = std::minmax_element(t->feedforward[a].begin(), t->feedforward[a].end());
    if (*vlo < lo || *vhi > hi) {
      // Worst sample, and how much slower the path must run: the input's dynamic part (beyond a / G(0)) falls at
      // least in proportion to a time stretch, so stretching by max(dynamic / room) is enough.
      std::size_t worst = 0;
      double excess = 0.0, stretch = 1.0;
      for (std::size_t k = 0; k < ref.size(); ++k) {
        const double u = t->feedforward[a][k], stat = inverse[a].staticInput(ref[k]), dynamic = u - stat;
        const double over = std::max(u - hi, lo - u);
        if (over > excess) {
          excess = over;
          worst = k;
        }
        const double room = dynamic > 0.0 ? hi - stat : lo - stat;
        if (over > 0.0 && dynamic / room > 0.0) stretch = std::max(stretch, dynamic / room);
      }
      const std::size_t at = worst < pre ? 0 : std::min(worst - pre, n - 1);
      return refuse(why_not, refusal, PathRefusal::kAmplifier,
                    std::string(path.field[a]) + ": the inverse of the nominal model says " + kAxisName[a] +
                        format(" needs %.3g V", *vlo) + format(" .. %.3g V", *vhi) + " at the amplifier input (worst " +
                        format("%.3g V", t->feedforward[a][worst]) + " near " + path.where(at) + "), outside " +
                        format("%.3g", lo) + format(" .. %.3g V", hi) +
                        format("; run it at least %.3g x slower (stretch the time) or shrink it", stretch));
    }
  }
  t->settling_samples = pre + samplesFor(r.path_settling_time, ts);
  t->trailing_samples = post;
  // The smooth approach from where the stage is (as TrajectoryBuilder::build's).
  const std::size_t approach = approachSamples(*t, r, s, from);
  if (approach + pre + n + post > cap) {
    return refuse(why_not, refusal, PathRefusal::kLength,
                  format("approach (%g s) and path together pass ", approach * ts) + capText(s) + " at " +
                      path.where(cap > approach + pre + post ? cap - approach - pre - post : 0));
  }
  fillApproach(t.get(), approach);
  t->description = std::string(shapeName(t->shape)) + " axes=" + std::to_string(r.axes) +
                   " mode=" + std::to_string(r.mode) + " samples=" + std::to_string(t->totalSamples());
  return t;
}

}  // namespace xystage_control
