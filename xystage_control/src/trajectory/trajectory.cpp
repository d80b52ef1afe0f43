// The functions of the move types (trajectory.h): the settings' rules, the approach every shape starts with, holds.
#include "xystage_control/trajectory/trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "xystage_params/config_error.h"

namespace xystage_control {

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

}  // namespace xystage_control
