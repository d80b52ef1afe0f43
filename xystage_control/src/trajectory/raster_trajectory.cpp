// RASTER goals (raster_trajectory.h): built as a sampled path and run through finishSampledPath, the same checks
// and the same inversion as PATH. Geometry (fast axis f, slow axis s, rectangle origin o and size L):
//  - fast axis: a triangle between o_f and o_f + L_f, one line (trace o_f -> o_f + L_f, retrace back) per
//    1 / raster_line_rate s; each turnaround is rounded by a parabola over +-tau about the tip (tau = turnaround x
//    the trace time; constant acceleration, so velocity is continuous), with the linear speed raised to
//    L_f / (T_trace - tau) so that the tips stay exactly on the rectangle's edges. The path starts and ends at
//    rest on the fast axis's origin edge. With a negative turnaround the corners are sharp (v = L_f / T_trace).
//  - slow axis, STAIRCASE: line j at o_s + j L_s / (lines - 1), the step to the next level taken during the
//    retrace by a quintic smooth step over the whole retrace; RAMP: o_s + L_s t / (lines / line_rate), linear.
//  - per-line metrics over the central 80 % of each trace (move_monitor.cpp): trace_starts / retrace_starts.
// A refusal for the amplifier range names a slowdown checked on the slower raster (finishSampledPath), the
// fastest line rate for this length on this axis (bisected on one line's inverse, rounded down and checked on the
// whole raster), the largest length at this rate and, when the origin is what is wrong, the origins that fit.
#include "xystage_control/trajectory/raster_trajectory.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "refusal_text.h"
#include "xystage_control/control/path_inversion.h"
#include "xystage_control/trajectory/path_trajectory.h"

namespace xystage_control {
namespace {

using refusal_text::format;
using refusal_text::kAxisName;

std::nullptr_t refuse(std::string* why_not, const std::string& reason) {
  if (why_not != nullptr) *why_not = reason;
  return nullptr;
}

/// Fast-axis position in [0, 1] of the unit rounded triangle at time t (trace time h, rounding tau, both s).
double unitRaster(double t, double h, double tau) {
  const double v = 1.0 / (h - tau);  // linear speed, per unit length
  const double period = 2.0 * h;
  const double phase = t - std::floor(t / period) * period;  // 0 .. 2h
  // Distance to the nearest tip and which tip (bottom at 0 and 2h, top at h).
  const bool near_top = std::abs(phase - h) < std::min(phase, period - phase);
  const double dt = near_top ? phase - h : (phase < h ? phase : phase - period);
  if (std::abs(dt) < tau) {
    const double blend = v * (dt * dt + tau * tau) / (2.0 * tau) - v * tau / 2.0;  // 0 at the tip
    return near_top ? 1.0 - blend : blend;
  }
  return near_top ? 1.0 - v * (std::abs(dt) - tau / 2.0) : v * (std::abs(dt) - tau / 2.0);
}

/// The fast axis's unit input: the inverse of `lines` unit lines at `rate`, with the preview/post-view rests.
std::vector<double> unitInput(const InverseModel& model, const TrajectorySettings& s, double rate, double tau_fraction,
                              std::size_t lines) {
  const double ts = s.sample_period, h = 0.5 / rate;
  const std::size_t n = static_cast<std::size_t>(std::llround(lines / rate / ts)) + 1;
  const std::size_t pre = static_cast<std::size_t>(std::llround(s.path_preview / ts));
  const std::size_t post = static_cast<std::size_t>(std::llround(s.path_postview / ts));
  std::vector<double> p(pre + n + post, 0.0);
  for (std::size_t k = 0; k < n; ++k) p[pre + k] = unitRaster(k * ts, h, tau_fraction * h);
  PathInversionSettings inversion;
  inversion.max_harmonic_frequency = s.max_harmonic_frequency;
  return invertPath(model, p, ts, inversion);
}

/// The raster of request r at line rate `rate` (Hz) on the Ts grid: the path proper, both axes.
SampledPath rasterPath(const TrajectoryRequest& r, double rate, double tau_fraction, double ts) {
  const int f = r.raster_fast_axis, sl = 1 - f;
  const double duration = r.raster_lines / rate;
  const double h = 0.5 / rate, tau = tau_fraction * h;
  const std::size_t n = static_cast<std::size_t>(std::llround(duration / ts)) + 1;
  const std::size_t lines = static_cast<std::size_t>(r.raster_lines);
  SampledPath path;
  path.sample_period = ts;
  path.field = {"raster (x)", "raster (y)"};
  path.reference[f].resize(n);
  path.reference[sl].resize(n);
  const double step = lines > 1 ? r.raster_size[sl] / (lines - 1) : 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = k * ts;
    path.reference[f][k] = r.raster_origin[f] + r.raster_size[f] * unitRaster(t, h, tau);
    double slow;
    if (r.raster_slow_mode == 1) {
      slow = r.raster_origin[sl] + r.raster_size[sl] * std::min(1.0, t / duration);
    } else {
      const double line = std::floor(t / (2.0 * h));
      const double in_line = t - line * 2.0 * h;
      double level = std::min(line, static_cast<double>(lines - 1));
      if (in_line > h && line + 1 < lines) level += smoothStep((in_line - h) / h);
      slow = r.raster_origin[sl] + step * level;
    }
    path.reference[sl][k] = slow;
  }
  return path;
}

/// Largest length L with o / G(0) + L w[k] inside [lo, hi] for every k (the input is linear in L at fixed o).
double largestLength(const std::vector<double>& w, double static_origin, double lo, double hi) {
  double best = std::numeric_limits<double>::infinity();
  for (double wk : w) {
    if (wk > 0.0) best = std::min(best, (hi - static_origin) / wk);
    if (wk < 0.0) best = std::min(best, (lo - static_origin) / wk);
  }
  return std::max(best, 0.0);
}

/// The fast axis's limit in the raster's own terms, for a refusal: the fastest line rate for this line from this
/// origin (by bisection on one line's inverse, then rounded down and checked on the whole raster), the longest line
/// at this rate from this origin, and the origins from which this line fits at this rate (the input is
/// o / G(0) + L w[k], w one unit line's inverse).
std::string fastAxisLimits(const TrajectorySettings& s, const std::array<InverseModel, 2>& inverse,
                           const TrajectoryRequest& r, double tau_fraction) {
  const int f = r.raster_fast_axis;
  const double length = r.raster_size[f], origin = r.raster_origin[f], rate = r.raster_line_rate;
  const double lo = s.voltage_min[f] + s.voltage_headroom, hi = s.voltage_max[f] - s.voltage_headroom;
  const double static_origin = inverse[f].staticInput(origin);
  const auto fits = [&](double trial) {
    return largestLength(unitInput(inverse[f], s, trial, tau_fraction, 1), static_origin, lo, hi) >= length;
  };
  double rate_ok = 0.0, rate_bad = rate;
  if (fits(0.05)) {
    rate_ok = 0.05;
    for (int i = 0; i < 24; ++i) {
      const double mid = std::sqrt(rate_ok * rate_bad);
      (fits(mid) ? rate_ok : rate_bad) = mid;
    }
  }
  const std::array<bool, 2> both{true, true};
  const auto accepted = [&](double trial) {
    return fitsAmplifier(s, inverse, both, rasterPath(r, trial, tau_fraction, s.sample_period).reference);
  };
  double named = rate_ok > 0.0 ? refusal_text::roundDown3(rate_ok) : 0.0;
  for (int i = 0; i < 8 && named > 0.0 && !accepted(named); ++i) named = refusal_text::roundDown3(0.98 * named);
  if (named > 0.0 && !accepted(named)) named = 0.0;

  const std::string line = format("a %.4g um line", length * 1e6) + format(" from %.4g um", origin * 1e6) + " (" +
                           refusal_text::sided(static_origin, lo, hi) + " V at rest)";
  std::string text =
      std::string("; on ") + kAxisName[f] +
      (named > 0.0 ? " the fastest line rate for " + line + format(" is %g Hz", named) : " no line rate fits " + line);
  const std::vector<double> w = unitInput(inverse[f], s, rate, tau_fraction, 1);
  const double longest = largestLength(w, static_origin, lo, hi);
  text += longest > 0.0
              ? format(", and the longest line at %g Hz", rate) + format(" from there is %.4g um", longest * 1e6)
              : format(", and at %g Hz none fits from there", rate);
  // The origins from which this line fits at this rate, rounded inward to 10 nm; named when this one is not among
  // them and the whole raster from both ends and the middle is accepted.
  const auto [w_lo, w_hi] = std::minmax_element(w.begin(), w.end());
  const double dc = inverse[f].dcGain();
  const double from = std::ceil(std::max(dc * (lo - length * *w_lo), s.travel_min[f]) * 1e8) / 1e8;
  const double to = std::floor(std::min(dc * (hi - length * *w_hi), s.travel_max[f] - length) * 1e8) / 1e8;
  const auto fitsFrom = [&](double trial_origin) {
    TrajectoryRequest moved = r;
    moved.raster_origin[f] = trial_origin;
    return fitsAmplifier(s, inverse, both, rasterPath(moved, rate, tau_fraction, s.sample_period).reference);
  };
  if (from <= to && (origin < from || origin > to) && fitsFrom(from) && fitsFrom(to) && fitsFrom(0.5 * (from + to))) {
    text += format("; at %g Hz ", rate) + format("a %.4g um line fits from an origin on ", length * 1e6) +
            kAxisName[f] + format(" in %.2f", from * 1e6) + format(" .. %.2f um", to * 1e6);
  } else if (from > to) {
    text += format("; at %g Hz no origin on ", rate) + kAxisName[f] + format(" holds a %.4g um line", length * 1e6);
  }
  return text;
}

}  // namespace

TrajectoryRequest rasterRequest(int fast_axis, double line_rate, std::int64_t lines, const AxisArray& origin,
                                const AxisArray& size, int slow_mode) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kRaster);
  r.axes = kAxisMaskX | kAxisMaskY;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  r.raster_fast_axis = fast_axis;
  r.raster_line_rate = line_rate;
  r.raster_lines = lines;
  r.raster_origin = origin;
  r.raster_size = size;
  r.raster_slow_mode = slow_mode;
  return r;
}

std::shared_ptr<PreparedTrajectory> buildRaster(const TrajectorySettings& s, const std::array<InverseModel, 2>& inverse,
                                                const TrajectoryRequest& r, const AxisArray& from,
                                                std::string* why_not) {
  const double ts = s.sample_period;
  if (r.axes != (kAxisMaskX | kAxisMaskY)) {
    return refuse(why_not, "RASTER needs axes = AXIS_XY (3), got " + std::to_string(r.axes));
  }
  if (r.raster_fast_axis != 0 && r.raster_fast_axis != 1) {
    return refuse(why_not, "raster_fast_axis must be 0 (X) or 1 (Y), got " + std::to_string(r.raster_fast_axis));
  }
  if (r.raster_slow_mode != 0 && r.raster_slow_mode != 1) {
    return refuse(why_not,
                  "raster_slow_mode must be 0 (STAIRCASE) or 1 (RAMP), got " + std::to_string(r.raster_slow_mode));
  }
  const std::pair<const char*, double> scalars[] = {
      {"raster_line_rate", r.raster_line_rate}, {"raster_origin[0]", r.raster_origin[0]},
      {"raster_origin[1]", r.raster_origin[1]}, {"raster_size[0]", r.raster_size[0]},
      {"raster_size[1]", r.raster_size[1]},     {"raster_turnaround", r.raster_turnaround}};
  for (const auto& [name, value] : scalars) {
    if (!std::isfinite(value)) return refuse(why_not, std::string(name) + " is not a finite number");
  }
  const int f = r.raster_fast_axis, sl = 1 - f;
  if (!(r.raster_line_rate > 0.0) || r.raster_line_rate > s.max_frequency) {
    return refuse(why_not, format("raster_line_rate %g Hz", r.raster_line_rate) +
                               format(" must be > 0 and at most max_frequency %g Hz", s.max_frequency));
  }
  if (r.raster_lines < 1) {
    return refuse(why_not, "raster_lines must be >= 1 (got " + std::to_string(r.raster_lines) + ")");
  }
  if (!(r.raster_size[f] > 0.0) || r.raster_size[sl] < 0.0) {
    return refuse(why_not, std::string("raster_size[") + std::to_string(f) +
                               "] (the fast axis's line length) must be > 0 m and raster_size[" + std::to_string(sl) +
                               "] >= 0 m");
  }
  const double tau_fraction = r.raster_turnaround == 0.0  ? s.raster_turnaround
                              : r.raster_turnaround < 0.0 ? 0.0
                                                          : r.raster_turnaround;
  if (tau_fraction > 0.1) {
    return refuse(why_not, format("raster_turnaround %g", r.raster_turnaround) +
                               " must be at most 0.1 of a trace, so that its central 80 % stays linear");
  }
  const double duration = r.raster_lines / r.raster_line_rate;
  if (duration + s.path_preview + s.path_postview > s.max_duration) {
    return refuse(why_not, format("raster_lines / raster_line_rate = %g s", duration) +
                               format(" with preview and post-view is above max_duration %g s", s.max_duration));
  }
  const double h = 0.5 / r.raster_line_rate;
  const std::size_t lines = static_cast<std::size_t>(r.raster_lines);
  SampledPath path = rasterPath(r, r.raster_line_rate, tau_fraction, ts);
  path.stretch_hint = "raster_line_rate / %g";
  path.stretched = [&r, tau_fraction, ts](double stretch) {
    return rasterPath(r, r.raster_line_rate / stretch, tau_fraction, ts).reference;
  };
  auto t = std::make_shared<PreparedTrajectory>();
  t->shape = Shape::kRaster;
  PathRefusal refusal = PathRefusal::kNone;
  std::string why;
  t = finishSampledPath(s, inverse, r, from, path, std::move(t), &why, &refusal);
  if (!t) {
    const double step = lines > 1 ? r.raster_size[sl] / (lines - 1) : 0.0;
    if (refusal == PathRefusal::kAmplifier && why.rfind(path.field[sl], 0) == 0) {
      why += r.raster_slow_mode == 1
                 ? format(
                       "; the slow axis's ramp (%.4g um/s, starting and stopping abruptly) is too fast for it: use a "
                       "lower line rate or more lines",
                       r.raster_size[sl] / duration * 1e6)
                 : format("; the slow axis's %.4g um step per line", step * 1e6) +
                       " is taken during one retrace: use more lines, RASTER_RAMP or a lower line rate";
    } else if (refusal == PathRefusal::kAmplifier) {
      why += fastAxisLimits(s, inverse, r, tau_fraction);
    }
    return refuse(why_not, why);
  }
  t->fast_axis = f;
  t->trace_samples = static_cast<std::size_t>(std::llround(h / ts));
  const std::size_t pre = static_cast<std::size_t>(std::llround(s.path_preview / ts));
  for (std::size_t j = 0; j < lines; ++j) {
    t->trace_starts.push_back(pre + static_cast<std::size_t>(std::llround(2.0 * j * h / ts)));
    t->retrace_starts.push_back(pre + static_cast<std::size_t>(std::llround((2.0 * j + 1.0) * h / ts)));
  }
  t->frequency = r.raster_line_rate;
  return t;
}

}  // namespace xystage_control
