#include "xystage_control/trajectory/trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "xystage_control/trajectory/path_trajectory.h"
#include "xystage_control/trajectory/identification_trajectory.h"
#include "xystage_params/config_error.h"

namespace xystage_control {
namespace {

const char* kAxisName[2] = {"x", "y"};

std::string format(const char* fmt, double a) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), fmt, a);
  return buffer;
}

std::string um(double metres) {
  return format("%.4g um", metres * 1e6);
}

bool fail(std::string* why_not, const std::string& reason) {
  if (why_not != nullptr) *why_not = reason;
  return false;
}

}  // namespace

double smoothStep(double s) {
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

std::size_t samplesFor(double seconds, double ts) {
  return static_cast<std::size_t>(std::llround(seconds / ts));
}

std::size_t approachSamples(const PreparedTrajectory& move, const TrajectoryRequest& request,
                            const TrajectorySettings& settings, const AxisArray& from) {
  double distance = 0.0;
  for (int a = 0; a < 2; ++a) {
    if (move.moving[a]) distance = std::max(distance, std::abs(move.first_point[a] - from[a]));
  }
  const double time = request.approach_time > 0.0
                          ? request.approach_time
                          : std::max(settings.min_approach_time, distance / settings.approach_speed);
  return samplesFor(time, settings.sample_period);
}

void fillApproach(PreparedTrajectory* move, std::size_t samples, bool hold_in_place) {
  move->approach_samples = samples;
  move->approach_blend.resize(samples);
  for (std::size_t k = 0; k < samples; ++k) {
    move->approach_blend[k] = hold_in_place ? 0.0 : smoothStep(static_cast<double>(k + 1) / samples);
  }
}

const char* shapeName(Shape shape) {
  switch (shape) {
    case Shape::kStep:
      return "STEP";
    case Shape::kStaircase:
      return "STAIRCASE";
    case Shape::kSine:
      return "SINE";
    case Shape::kTriangle:
      return "TRIANGLE";
    case Shape::kCircle:
      return "CIRCLE";
    case Shape::kPath:
      return "PATH";
    case Shape::kRaster:
      return "RASTER";
    case Shape::kIdentify:
      return "IDENTIFY";
  }
  return "UNKNOWN";
}

// Field names are the struct's own ("max_frequency", "travel_min[1]"); the controller's loader maps them to
// controller.yaml's trajectory/ keys, stage.yaml and plant.yaml's sample_period.
void TrajectorySettings::validate() const {
  using xystage_params::element;
  using xystage_params::require;
  using xystage_params::requireRelated;
  auto positive = [](double v, const char* field, const char* unit) {
    require(v > 0.0 && std::isfinite(v), field, std::string("must be > 0 ") + unit);
  };
  positive(sample_period, "sample_period", "s");
  positive(max_frequency, "max_frequency", "Hz");
  positive(max_harmonic_frequency, "max_harmonic_frequency", "Hz");
  positive(max_duration, "max_duration", "s");
  positive(default_step_duration, "default_step_duration", "s");
  positive(approach_speed, "approach_speed", "m/s");
  positive(path_max_speed, "path_max_speed", "m/s");
  positive(path_max_acceleration, "path_max_acceleration", "m/s^2");
  require(path_preview >= 0.0 && std::isfinite(path_preview), "path_preview", "must be >= 0 s");
  require(path_postview >= 0.0 && std::isfinite(path_postview), "path_postview", "must be >= 0 s");
  require(raster_turnaround > 0.0 && raster_turnaround <= 0.1, "raster_turnaround",
          "must be in (0, 0.1] (fraction of a trace; the central 80 % stays linear)");
  for (const auto& [field, v] : {std::pair<const char*, double>{"min_approach_time", min_approach_time},
                                 std::pair<const char*, double>{"step_pre_hold", step_pre_hold},
                                 std::pair<const char*, double>{"min_settling_time", min_settling_time},
                                 std::pair<const char*, double>{"voltage_headroom", voltage_headroom},
                                 std::pair<const char*, double>{"max_command_step", max_command_step}}) {
    require(v >= 0.0 && std::isfinite(v), field,
            std::string("must be >= 0 ") +
                (std::string(field) == "voltage_headroom" || std::string(field) == "max_command_step" ? "V" : "s"));
  }
  require(default_cycles >= 1, "default_cycles", "must be >= 1");
  require(default_settling_cycles >= 0, "default_settling_cycles", "must be >= 0");
  require(default_harmonics >= 1, "default_harmonics", "must be >= 1");
  for (int a = 0; a < 2; ++a) {
    requireRelated(travel_min[a] < travel_max[a], {element("travel_min", a), element("travel_max", a)},
                   "travel_min must be < travel_max (m)");
    requireRelated(voltage_min[a] + 2 * voltage_headroom < voltage_max[a],
                   {element("voltage_min", a), "voltage_headroom", element("voltage_max", a)},
                   "voltage_min + 2 voltage_headroom must be < voltage_max (V)");
  }
  const std::string nyquist = " Hz, the sampling's Nyquist frequency)";
  requireRelated(max_frequency < 0.5 / sample_period, {"max_frequency", "sample_period"},
                 "max_frequency must be below 1 / (2 sample_period) (" + std::to_string(0.5 / sample_period) + nyquist);
  requireRelated(
      max_harmonic_frequency < 0.5 / sample_period, {"max_harmonic_frequency", "sample_period"},
      "max_harmonic_frequency must be below 1 / (2 sample_period) (" + std::to_string(0.5 / sample_period) + nyquist);
}

std::shared_ptr<PreparedTrajectory> makeHold(ControllerMode mode, const AxisArray& dc_gain) {
  auto hold = std::make_shared<PreparedTrajectory>();
  hold->kind = PreparedTrajectory::Kind::kHold;
  hold->mode = {mode, mode};
  hold->dc_gain = dc_gain;
  hold->description = "hold";
  return hold;
}

TrajectoryBuilder::TrajectoryBuilder(TrajectorySettings settings, std::array<InverseModel, 2> inverse)
    : settings_(std::move(settings)), inverse_(std::move(inverse)) {
  settings_.validate();
}

std::shared_ptr<PreparedTrajectory> TrajectoryBuilder::buildLinear(const TrajectoryRequest& r, const AxisArray& from,
                                                                   std::string* why_not) const {
  const TrajectorySettings& s = settings_;
  const double ts = s.sample_period;
  if (!r.input_error.empty()) {
    fail(why_not, r.input_error);
    return nullptr;
  }
  if (r.type == static_cast<int>(Shape::kIdentify)) return buildIdentification(r, from, s, inverse_, why_not);
  // ---- fields that every shape shares ----
  if (r.type < 0 || r.type > static_cast<int>(Shape::kRaster)) {
    fail(why_not, "type " + std::to_string(r.type) +
                      " is not a supported shape (STEP=0, STAIRCASE=1, SINE=2, TRIANGLE=3, CIRCLE=4, IDENTIFY=5, "
                      "PATH=6, RASTER=7)");
    return nullptr;
  }
  const Shape shape = static_cast<Shape>(r.type);
  if (r.mode != static_cast<int>(ControllerMode::kFeedback) &&
      r.mode != static_cast<int>(ControllerMode::kFeedforwardFeedback) &&
      r.mode != static_cast<int>(ControllerMode::kFeedforward)) {
    fail(why_not, "mode " + std::to_string(r.mode) +
                      " cannot track a trajectory: use FEEDBACK=1, FEEDFORWARD_FEEDBACK=2 or FEEDFORWARD=3");
    return nullptr;
  }
  if (r.axes < 1 || r.axes > 3) {
    fail(why_not, "axes " + std::to_string(r.axes) + " is not a valid mask (AXIS_X=1, AXIS_Y=2, AXIS_XY=3)");
    return nullptr;
  }
  if (shape == Shape::kCircle && r.axes != 3) {
    fail(why_not, "CIRCLE needs axes = AXIS_XY (3), got " + std::to_string(r.axes));
    return nullptr;
  }
  const std::pair<const char*, double> scalars[] = {
      {"target[0]", r.target[0]},   {"target[1]", r.target[1]},        {"step_height", r.step_height},
      {"step_dwell", r.step_dwell}, {"duration", r.duration},          {"offset[0]", r.offset[0]},
      {"offset[1]", r.offset[1]},   {"amplitude", r.amplitude},        {"frequency", r.frequency},
      {"speed", r.speed},           {"approach_time", r.approach_time}};
  for (const auto& [name, value] : scalars) {
    if (!std::isfinite(value)) {
      fail(why_not, std::string(name) + " is not a finite number");
      return nullptr;
    }
  }
  if (!std::isfinite(from[0]) || !std::isfinite(from[1])) {
    fail(why_not, "the stage's current position is unknown (no valid sample yet)");
    return nullptr;
  }
  const std::pair<const char*, std::int64_t> counts[] = {{"step_count", r.step_count},
                                                         {"cycles", r.cycles},
                                                         {"settling_cycles", r.settling_cycles},
                                                         {"harmonics", r.harmonics}};
  for (const auto& [name, value] : counts) {
    if (value < 0) {
      fail(why_not, std::string(name) + " must not be negative (got " + std::to_string(value) + ")");
      return nullptr;
    }
  }
  const std::pair<const char*, double> non_negative[] = {{"duration", r.duration},   {"approach_time", r.approach_time},
                                                         {"speed", r.speed},         {"step_dwell", r.step_dwell},
                                                         {"frequency", r.frequency}, {"amplitude", r.amplitude}};
  for (const auto& [name, value] : non_negative) {
    if (value < 0.0) {
      fail(why_not, std::string(name) + format(" must not be negative (got %g)", value));
      return nullptr;
    }
  }
  if (r.direction < -1 || r.direction > 1) {
    fail(why_not, "direction must be +1 (counter-clockwise), -1 (clockwise) or 0 (default +1), got " +
                      std::to_string(r.direction));
    return nullptr;
  }

  if (shape == Shape::kPath) return buildPath(s, inverse_, r, from, why_not);
  if (shape == Shape::kRaster) return buildRaster(s, inverse_, r, from, why_not);

  auto t = std::make_shared<PreparedTrajectory>();
  t->shape = shape;
  const ControllerMode mode = static_cast<ControllerMode>(r.mode);
  t->mode = {mode, mode};
  t->moving = {(r.axes & kAxisMaskX) != 0, (r.axes & kAxisMaskY) != 0};
  t->dc_gain = {inverse_[0].dcGain(), inverse_[1].dcGain()};

  // ---- the trajectory proper, sampled at Ts ----
  std::size_t proper = 0;
  bool approach_is_hold = false;
  auto periodicSetup = [&](double frequency, std::int64_t harmonics_needed) -> bool {
    if (!(frequency > 0.0))
      return fail(why_not, std::string(shapeName(shape)) + " needs frequency > 0 Hz (or speed > 0 m/s for CIRCLE)");
    if (frequency > s.max_frequency) {
      return fail(why_not, format("frequency %g Hz", frequency) +
                               format(" is above the %g Hz limit (max_frequency)", s.max_frequency));
    }
    const double top = frequency * (2.0 * harmonics_needed - 1.0);
    if (top > s.max_harmonic_frequency) {
      return fail(why_not,
                  format("the highest inverted harmonic (%g Hz)", top) +
                      format(" is above the %g Hz up to which the identified model is used (max_harmonic_frequency); "
                             "use fewer harmonics or a lower frequency",
                             s.max_harmonic_frequency));
    }
    t->frequency = frequency;
    t->settling_cycles =
        r.settling_cycles > 0
            ? r.settling_cycles
            : std::max<std::int64_t>(s.default_settling_cycles,
                                     static_cast<std::int64_t>(std::ceil(s.min_settling_time * frequency)));
    const std::int64_t cycles = r.cycles > 0 ? r.cycles : t->settling_cycles + s.default_cycles;
    if (cycles <= t->settling_cycles) {
      return fail(why_not, "cycles (" + std::to_string(cycles) + ") must exceed settling_cycles (" +
                               std::to_string(t->settling_cycles) + "), or nothing is left to measure");
    }
    if (cycles / frequency > s.max_duration) {
      return fail(why_not, format("the move would last %g s", cycles / frequency) +
                               format(", above max_duration %g s", s.max_duration));
    }
    proper = samplesFor(cycles / frequency, ts);
    t->settling_samples = samplesFor(t->settling_cycles / frequency, ts);
    return true;
  };

  std::array<PeriodicSignal, 2> series;  // position series of periodic shapes, per axis
  switch (shape) {
    case Shape::kStep: {
      const double duration = r.duration > 0.0 ? r.duration : s.default_step_duration;
      if (duration > s.max_duration) {
        fail(why_not, format("duration %g s", duration) + format(" is above max_duration %g s", s.max_duration));
        return nullptr;
      }
      proper = std::max<std::size_t>(1, samplesFor(duration, ts));
      for (int a = 0; a < 2; ++a) {
        if (!t->moving[a]) continue;
        t->first_point[a] = r.target[a];
        t->reference[a].assign(proper, r.target[a]);
      }
      approach_is_hold = true;  // a step starts from where the stage is: the approach only holds
      break;
    }
    case Shape::kStaircase: {
      if (r.step_count < 1) {
        fail(why_not, "STAIRCASE needs step_count >= 1 (got " + std::to_string(r.step_count) + ")");
        return nullptr;
      }
      const std::size_t dwell = samplesFor(r.step_dwell, ts);
      if (dwell < 2) {
        fail(why_not, format("step_dwell %g s", r.step_dwell) + " is shorter than two samples");
        return nullptr;
      }
      const double duration = (r.step_count + 1) * r.step_dwell;
      if (duration > s.max_duration) {
        fail(why_not,
             format("the staircase would last %g s", duration) + format(", above max_duration %g s", s.max_duration));
        return nullptr;
      }
      proper = dwell * static_cast<std::size_t>(r.step_count + 1);
      for (int a = 0; a < 2; ++a) {
        if (!t->moving[a]) continue;
        t->first_point[a] = r.target[a];
        t->reference[a].resize(proper);
        for (std::size_t k = 0; k < proper; ++k)
          t->reference[a][k] = r.target[a] + static_cast<double>(k / dwell) * r.step_height;
      }
      break;
    }
    case Shape::kSine:
    case Shape::kTriangle: {
      if (!(r.amplitude > 0.0)) {
        fail(why_not, std::string(shapeName(shape)) + " needs amplitude > 0 m");
        return nullptr;
      }
      const std::int64_t harmonics =
          shape == Shape::kTriangle ? (r.harmonics > 0 ? r.harmonics : s.default_harmonics) : 1;
      if (!periodicSetup(r.frequency, harmonics)) return nullptr;
      for (int a = 0; a < 2; ++a) {
        if (!t->moving[a]) continue;
        series[a] = shape == Shape::kSine
                        ? PeriodicSignal{r.offset[a], {{r.frequency, r.amplitude, 0.0}}}
                        : triangleSeries(r.offset[a], r.amplitude, r.frequency, static_cast<int>(harmonics));
        t->reference[a].resize(proper);
        for (std::size_t k = 0; k < proper; ++k) {
          const double phase = 2.0 * M_PI * r.frequency * k * ts;
          t->reference[a][k] =
              r.offset[a] + r.amplitude * (shape == Shape::kSine ? std::sin(phase) : unitTriangle(phase));
        }
        t->first_point[a] = t->reference[a][0];
      }
      break;
    }
    case Shape::kCircle: {
      if (!(r.amplitude > 0.0)) {
        fail(why_not, "CIRCLE needs amplitude (the radius) > 0 m");
        return nullptr;
      }
      const double frequency = r.speed > 0.0 ? r.speed / (2.0 * M_PI * r.amplitude) : r.frequency;
      if (!periodicSetup(frequency, 1)) return nullptr;
      const double direction = r.direction < 0 ? -1.0 : 1.0;
      t->centre = r.offset;
      t->radius = r.amplitude;
      // x = cx + r cos(phi) = cx + r sin(w t + pi/2); y = cy + r sin(direction w t): Eq. (40) per axis, 90 deg apart.
      series[0] = PeriodicSignal{r.offset[0], {{frequency, r.amplitude, M_PI / 2.0}}};
      series[1] = PeriodicSignal{r.offset[1], {{frequency, direction * r.amplitude, 0.0}}};
      for (int a = 0; a < 2; ++a) {
        t->reference[a].resize(proper);
        for (std::size_t k = 0; k < proper; ++k) t->reference[a][k] = series[a].evaluate(k * ts);
        t->first_point[a] = t->reference[a][0];
      }
      break;
    }
    case Shape::kPath:
    case Shape::kRaster:
      break;  // built by buildPath / buildRaster above
    case Shape::kIdentify:  // built by buildIdentification above
      return nullptr;
  }

  // ---- feedforward: Eqs. (40)/(42) for periodic shapes, a / G(0) for levels ----
  for (int a = 0; a < 2; ++a) {
    if (!t->moving[a]) continue;
    std::vector<double>& ff = t->feedforward[a];
    ff.resize(proper);
    if (shape == Shape::kStep || shape == Shape::kStaircase) {
      for (std::size_t k = 0; k < proper; ++k) ff[k] = inverse_[a].staticInput(t->reference[a][k]);
    } else {
      const PeriodicSignal input = inverse_[a].invert(series[a]);
      for (std::size_t k = 0; k < proper; ++k) ff[k] = input.evaluate(k * ts);
    }
  }

  // ---- checks on the whole path: travel, then the voltage the inverse model says it needs ----
  for (int a = 0; a < 2; ++a) {
    if (!t->moving[a]) continue;
    const auto [lo, hi] = std::minmax_element(t->reference[a].begin(), t->reference[a].end());
    if (*lo < s.travel_min[a] || *hi > s.travel_max[a]) {
      fail(why_not, std::string(kAxisName[a]) + " axis: the path spans " + um(*lo) + " .. " + um(*hi) +
                        ", outside the travel " + um(s.travel_min[a]) + " .. " + um(s.travel_max[a]));
      return nullptr;
    }
    const auto [vlo, vhi] = std::minmax_element(t->feedforward[a].begin(), t->feedforward[a].end());
    const double allowed_lo = s.voltage_min[a] + s.voltage_headroom, allowed_hi = s.voltage_max[a] - s.voltage_headroom;
    if (*vlo < allowed_lo || *vhi > allowed_hi) {
      fail(why_not, std::string(kAxisName[a]) + " axis: the inverse of the nominal model says this path needs " +
                        format("%.3g V", *vlo) + " .. " + format("%.3g V", *vhi) + " at the amplifier input, outside " +
                        format("%.3g", allowed_lo) + format(" .. %.3g V", allowed_hi) +
                        "; no controller can follow it. Lower the amplitude, frequency or speed, or move the centre");
      return nullptr;
    }
  }

  // ---- the smooth approach from where the stage is (a STEP only holds where it is first) ----
  const std::size_t approach =
      approach_is_hold ? samplesFor(r.approach_time > 0.0 ? r.approach_time : s.step_pre_hold, ts)
                       : approachSamples(*t, r, s, from);
  if ((approach + proper) * ts > s.max_duration) {
    fail(why_not, format("approach and trajectory would last %g s", (approach + proper) * ts) +
                      format(", above max_duration %g s", s.max_duration));
    return nullptr;
  }
  fillApproach(t.get(), approach, approach_is_hold);
  t->description = std::string(shapeName(shape)) + " axes=" + std::to_string(r.axes) +
                   " mode=" + std::to_string(r.mode) + " samples=" + std::to_string(t->totalSamples());
  return t;
}

}  // namespace xystage_control
