// PATH goals and the checks every sampled path (PATH, RASTER) passes: path_trajectory.h.
#include "xystage_control/trajectory/path_trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "refusal_text.h"
#include "xystage_control/control/path_inversion.h"

namespace xystage_control {
namespace {

using refusal_text::format;
using refusal_text::kAxisName;
using refusal_text::sided;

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

/// The clamped cubic spline through (time_i, values_i) sampled on the Ts grid from time_0 to the last time.
std::vector<double> splineOnGrid(const std::vector<double>& time, const std::vector<double>& values, double ts) {
  const double duration = time.back() - time.front();
  const std::size_t grid = static_cast<std::size_t>(std::ceil(duration / ts - 1e-9)) + 1;
  const ClampedCubicSpline spline(time, values);
  std::vector<double> p(grid);
  for (std::size_t k = 0; k < grid; ++k) p[k] = spline(std::min(time.front() + k * ts, time.back()));
  return p;
}

/// The grid path `p` run `stretch` times slower, linearly interpolated (for a path that says no better way).
std::vector<double> linearlyStretched(const std::vector<double>& p, double stretch) {
  if (p.empty()) return p;
  const std::size_t n = static_cast<std::size_t>(std::ceil((p.size() - 1) * stretch - 1e-9)) + 1;
  std::vector<double> q(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double at = std::min(k / stretch, static_cast<double>(p.size() - 1));
    const std::size_t i = std::min(static_cast<std::size_t>(at), p.size() - 1);
    q[k] = i + 1 < p.size() ? p[i] + (at - i) * (p[i + 1] - p[i]) : p[i];
  }
  return q;
}

/// The trajectory proper's feedforward: the non-causal inverse of p with `pre` and `post` samples of rest.
std::vector<double> restedInverse(const InverseModel& model, const std::vector<double>& p, std::size_t pre,
                                  std::size_t post, const TrajectorySettings& s, std::vector<double>* rested) {
  rested->assign(pre, p.front());
  rested->insert(rested->end(), p.begin(), p.end());
  rested->insert(rested->end(), post, p.back());
  PathInversionSettings inversion;
  inversion.max_harmonic_frequency = s.max_harmonic_frequency;
  return invertPath(model, *rested, s.sample_period, inversion);
}

/// How much slower a path must run, to first order, for its input u (of reference ref) to fit lo .. hi: the
/// dynamic part beyond r / G(0) falls about in proportion to a time stretch. 1 when it fits; infinity when the
/// static part alone leaves no room where the input is outside.
double firstOrderStretch(const InverseModel& model, const std::vector<double>& ref, const std::vector<double>& u,
                         double lo, double hi) {
  double stretch = 1.0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    const double stat = model.staticInput(ref[k]), dynamic = u[k] - stat;
    if (u[k] >= lo && u[k] <= hi) continue;
    const double room = dynamic > 0.0 ? hi - stat : lo - stat;
    if (!(dynamic / room > 0.0)) return std::numeric_limits<double>::infinity();
    stretch = std::max(stretch, dynamic / room);
  }
  return stretch;
}

/// The path run `factor` times slower (as path.stretched builds it), or empty when that passes the length cap.
std::array<std::vector<double>, 2> slowerPath(const TrajectorySettings& s, const std::array<bool, 2>& moving,
                                              const SampledPath& path, double factor, std::size_t rests) {
  std::array<std::vector<double>, 2> slower;
  if (path.stretched) {
    slower = path.stretched(factor);
  } else {
    for (int a = 0; a < 2; ++a) slower[a] = linearlyStretched(path.reference[a], factor);
  }
  const std::size_t cap = samplesFor(s.max_duration, s.sample_period);
  for (int a = 0; a < 2; ++a) {
    if (moving[a] && (slower[a].empty() || slower[a].size() + rests > cap)) return {};
  }
  return slower;
}

/// A factor of 3 significant digits by which the path run slower fits the amplifier range on every moving axis,
/// checked on that slower path: from the first-order `estimate` up until one fits, then bisected down towards the
/// last that did not. 0 when none does whose move stays within max_duration.
double checkedStretch(const TrajectorySettings& s, const std::array<InverseModel, 2>& inverse,
                      const std::array<bool, 2>& moving, const SampledPath& path, double estimate, std::size_t rests) {
  if (!std::isfinite(estimate)) return 0.0;
  const auto fits = [&](double factor, double* needed) {
    const auto slower = slowerPath(s, moving, path, factor, rests);
    if (slower[moving[0] ? 0 : 1].empty()) {
      *needed = std::numeric_limits<double>::infinity();
      return false;
    }
    return fitsAmplifier(s, inverse, moving, slower, needed);
  };
  double refused = 1.0, factor = refusal_text::roundUp3(std::max(estimate, 1.01)), needed = 1.0;
  for (int attempt = 0; !fits(factor, &needed); ++attempt) {
    if (attempt == 16 || !std::isfinite(needed)) return 0.0;
    refused = factor;
    factor = refusal_text::roundUp3(factor * needed);
    needed = 1.0;
  }
  for (int i = 0; i < 5; ++i) {
    const double mid = refusal_text::roundUp3(std::sqrt(refused * factor));
    if (mid <= refused || mid >= factor) break;
    (fits(mid, &needed) ? factor : refused) = mid;
  }
  return factor;
}

}  // namespace

bool fitsAmplifier(const TrajectorySettings& s, const std::array<InverseModel, 2>& inverse,
                   const std::array<bool, 2>& moving, const std::array<std::vector<double>, 2>& path, double* stretch) {
  const std::size_t pre = samplesFor(s.path_preview, s.sample_period);
  const std::size_t post = samplesFor(s.path_postview, s.sample_period);
  bool fits = true;
  for (int a = 0; a < 2; ++a) {
    if (!moving[a] || path[a].empty()) continue;
    std::vector<double> ref;
    const std::vector<double> u = restedInverse(inverse[a], path[a], pre, post, s, &ref);
    const double lo = s.voltage_min[a] + s.voltage_headroom, hi = s.voltage_max[a] - s.voltage_headroom;
    const auto [vlo, vhi] = std::minmax_element(u.begin(), u.end());
    if (*vlo >= lo && *vhi <= hi) continue;
    fits = false;
    if (stretch == nullptr) break;
    *stretch = std::max({*stretch, 1.02, firstOrderStretch(inverse[a], ref, u, lo, hi)});
  }
  return fits;
}

std::string SampledPath::where(std::size_t k) const {
  const double t = static_cast<double>(k) * sample_period;
  if (user_time.empty()) return "sample " + std::to_string(k) + format(" (t = %g s)", t);
  const double absolute = user_time.front() + t;
  const auto it = std::upper_bound(user_time.begin(), user_time.end(), absolute);
  const std::size_t i = it == user_time.begin() ? 0 : static_cast<std::size_t>(it - user_time.begin()) - 1;
  if (i + 1 >= user_time.size() || user_time[i] == absolute)
    return "sample " + std::to_string(i) + format(" (t = %g s)", absolute);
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
                    std::string(names[a]) + " has " + std::to_string(values[a]->size()) + " samples, " + names[1 - a] +
                        " has " + std::to_string(n) + ": one value per sample on each moving axis");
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
                      "path_time[" + std::to_string(i) + format("] = %g s", time[i]) + " (sample " + std::to_string(i) +
                          format(") puts the path at %g s", time[i] - time[0]) + ", beyond " + capText(s) +
                          " less the preview and post-view");
      }
    }
    path.user_time = time;
    for (int a = 0; a < 2; ++a) {
      if (moving[a]) path.reference[a] = splineOnGrid(time, *values[a], ts);
    }
  }
  // Slower, as the user would send it: the times scaled (sample-exact paths given times i Ts first).
  path.stretch_hint = timed ? "path_time x %g" : "path_time[i] = i x Ts x %g";
  path.stretched = [&r, &values, moving, n, ts, timed](double stretch) {
    std::vector<double> time(n);
    for (std::size_t i = 0; i < n; ++i) time[i] = (timed ? r.path_time[i] : static_cast<double>(i) * ts) * stretch;
    std::array<std::vector<double>, 2> slower;
    for (int a = 0; a < 2; ++a) {
      if (moving[a]) slower[a] = splineOnGrid(time, *values[a], ts);
    }
    return slower;
  };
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
    // The furthest excursion outside the travel is what the user must shrink; the first crossing says from when.
    std::size_t first = n, worst = n;
    double furthest = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double outside = std::max(s.travel_min[a] - p[k], p[k] - s.travel_max[a]);
      if (outside <= 0.0) continue;
      if (first == n) first = k;
      if (outside > furthest) {
        furthest = outside;
        worst = k;
      }
    }
    if (worst < n) {
      const double lo_um = s.travel_min[a] * 1e6, hi_um = s.travel_max[a] * 1e6;
      return refuse(why_not, refusal, PathRefusal::kTravel,
                    std::string(field) + ": " + kAxisName[a] + " reaches " + sided(p[worst] * 1e6, lo_um, hi_um) +
                        " um at " + path.where(worst) + format(", its furthest outside the travel %.4g", lo_um) +
                        format(" .. %.4g um", hi_um) +
                        (first < worst ? " (outside from " + path.where(first) + ")" : std::string()));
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
  for (int a = 0; a < 2; ++a) {
    if (!t->moving[a]) continue;
    std::vector<double>& ref = t->reference[a];
    t->feedforward[a] = restedInverse(inverse[a], path.reference[a], pre, post, s, &ref);
    t->first_point[a] = ref.front();
  }
  for (int a = 0; a < 2; ++a) {
    if (!t->moving[a]) continue;
    const std::vector<double>& ref = t->reference[a];
    const std::vector<double>& u = t->feedforward[a];
    const double lo = s.voltage_min[a] + s.voltage_headroom, hi = s.voltage_max[a] - s.voltage_headroom;
    const auto [vlo, vhi] = std::minmax_element(u.begin(), u.end());
    if (*vlo >= lo && *vhi <= hi) continue;
    std::size_t worst = 0;
    double excess = 0.0;
    for (std::size_t k = 0; k < ref.size(); ++k) {
      const double over = std::max(u[k] - hi, lo - u[k]);
      if (over > excess) {
        excess = over;
        worst = k;
      }
    }
    const std::size_t at = worst < pre ? 0 : std::min(worst - pre, n - 1);
    std::string why = std::string(path.field[a]) + ": the inverse of the nominal model says " + kAxisName[a] +
                      " needs " + sided(*vlo, lo, hi) + " V .. " + sided(*vhi, lo, hi) +
                      " V at the amplifier input (worst " + sided(u[worst], lo, hi) + " V near " + path.where(at) +
                      "), outside " + format("%.3g", lo) + format(" .. %.3g V", hi);
    const double stretch =
        checkedStretch(s, inverse, t->moving, path, firstOrderStretch(inverse[a], ref, u, lo, hi), pre + post);
    if (stretch > 0.0) {
      why += format("; it fits run %g x slower (", stretch) + format(path.stretch_hint, stretch) +
             "; checked on the slower path) or shrunk";
    } else {
      // No slowdown helps: the positions themselves leave the dynamic part no room (or it would pass the cap).
      const double dc = inverse[a].dcGain();
      why += "; no slower run within max_duration fits: near there the position alone needs " +
             format("%.3g V (r / G(0)); ", inverse[a].staticInput(ref[worst])) + "keep the path further inside " +
             format("%.4g", std::min(lo * dc, hi * dc) * 1e6) +
             format(" .. %.4g um", std::max(lo * dc, hi * dc) * 1e6) + ", the positions the range holds at rest";
    }
    return refuse(why_not, refusal, PathRefusal::kAmplifier, why);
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
