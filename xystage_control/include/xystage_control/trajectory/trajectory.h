// The types of a move of the Trajectory action: the request, the builder's settings and the prepared move the loop
// plays (the builder: trajectory_builder.h). Moves are built and checked off-line: the whole reference and feedforward
// are sampled at Ts before anything moves (the paper computes u_ff off-line too), validated against the
// travel, the amplifier range and the model's frequency range, and handed to the loop as one object.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "xystage_control/hysteresis/prandtl_ishlinskii.h"
#include "xystage_driver/sample.h"

namespace xystage_control {

using xystage_driver::AxisArray;
using xystage_driver::ControllerMode;

/// Numerically identical to xystage_msgs/TrajectoryGoal's type constants.
enum class Shape : std::uint8_t {
  kStep = 0,
  kStaircase = 1,
  kSine = 2,
  kTriangle = 3,
  kCircle = 4,
  kIdentify = 5,  ///< identification excitation (identification_trajectory.h)
  kPath = 6,      ///< user samples (path_trajectory.h)
  kRaster = 7,    ///< raster scan (raster_trajectory.h)
};
const char* shapeName(Shape shape);

constexpr std::uint8_t kAxisMaskX = 1;
constexpr std::uint8_t kAxisMaskY = 2;

/// ROS-free mirror of xystage_msgs/TrajectoryGoal (SI units; see Trajectory.action for the meaning of each
/// field). Counts are signed here so that a negative count from a C++ caller is caught, not wrapped.
struct TrajectoryRequest {
  int type = 0;
  int axes = kAxisMaskX;
  int mode = static_cast<int>(ControllerMode::kFeedback);
  AxisArray target{};
  double step_height = 0.0;
  std::int64_t step_count = 0;
  double step_dwell = 0.0;
  double duration = 0.0;
  AxisArray offset{};
  double amplitude = 0.0;
  double frequency = 0.0;
  double speed = 0.0;
  int direction = 0;
  std::int64_t cycles = 0;
  std::int64_t settling_cycles = 0;
  std::int64_t harmonics = 0;
  double approach_time = 0.0;
  // ---- PATH and RASTER (see Trajectory.action) ----
  std::vector<double> path_time;    ///< s; empty: path_x / path_y are samples at sample_period
  std::vector<double> path_x;       ///< m
  std::vector<double> path_y;       ///< m
  double path_settling_time = 0.0;  ///< s of the path (PATH and RASTER) left out of the metrics
  int raster_fast_axis = 0;         ///< 0 = X, 1 = Y
  double raster_line_rate = 0.0;    ///< Hz, lines (trace + retrace) per second
  std::int64_t raster_lines = 0;
  AxisArray raster_origin{};       ///< m, corner of the rectangle (x, y)
  AxisArray raster_size{};         ///< m, extent along x and y
  int raster_slow_mode = 0;        ///< 0 = staircase (steps during the retrace), 1 = ramp
  double raster_turnaround = 0.0;  ///< fraction of a trace per rounded turnaround (0 = default, < 0 = sharp)
  std::int64_t raster_pixels = 0;  ///< RASTER: pixels per line of the PIXEL_CLOCK trigger (0 = no pixel clock)
  double in_position_tolerance = 0.0;  ///< m, IN_POSITION trigger tolerance (0 = kDefaultInPositionTolerance)
  double in_position_dwell = 0.0;      ///< s within the tolerance before IN_POSITION (0 = kDefaultInPositionDwell)
  /// Set by a message conversion that could not map the request (joint_trajectory): build() refuses with it.
  std::string input_error;
  // IDENTIFY (identification_trajectory.h).
  int excitation = 0;               ///< identification::ExcitationKind
  double excitation_amplitude = 0;  ///< V open loop, m closed loop (peak)
  AxisArray bias{};                 ///< V, open loop: excited axis's centre, other axis's constant voltage
  double band_min = 0.0;            ///< Hz
  double band_max = 0.0;            ///< Hz
  double excitation_period = 0.0;   ///< s
  double crest_factor = 0.0;
  std::int64_t seed = 0;
};

/// Limits and defaults the builder applies (config/controller.yaml, config/stage.yaml).
struct TrajectorySettings {
  double sample_period = 5e-5;             ///< s
  AxisArray travel_min{0.0, 0.0};          ///< m
  AxisArray travel_max{4.1e-5, 4.1e-5};    ///< m
  AxisArray voltage_min{0.0, 0.0};         ///< V
  AxisArray voltage_max{10.0, 10.0};       ///< V
  double voltage_headroom = 0.0;           ///< V kept free at both ends of the range for the feedback
  double max_frequency = 200.0;            ///< Hz, fundamental of SINE/TRIANGLE/CIRCLE
  double max_harmonic_frequency = 2000.0;  ///< Hz, highest harmonic inverted (model validity, Ts)
  double max_duration = 60.0;              ///< s, whole move (memory: 4 doubles per sample)
  double default_step_duration = 0.2;      ///< s
  std::int64_t default_cycles = 5;
  std::int64_t default_settling_cycles = 2;
  double min_settling_time = 1.0;      ///< s, settling window at least this long (13 x the slowest pole of Gxx, 79 ms)
  std::int64_t default_harmonics = 5;  ///< odd harmonics of a triangle's feedforward (k = 1..9)
  double approach_speed = 1e-4;        ///< m/s, average speed of the smooth approach
  double min_approach_time = 0.05;     ///< s
  double step_pre_hold = 0.01;         ///< s, hold before a STEP so that it starts from rest
  // PATH and RASTER (path_trajectory.h).
  double path_preview = 0.01;           ///< s of rest at the first point before the path (the inverse anticipates)
  double path_postview = 0.01;          ///< s of rest at the last point after it (the inverse's tail)
  double path_max_speed = 5e-3;         ///< m/s per axis
  double path_max_acceleration = 50.0;  ///< m/s^2 per axis
  double raster_turnaround = 0.1;       ///< default fraction of a trace spent on each rounded turnaround
  /// V, largest change of an IDENTIFY excitation's command between two samples (the driver's safety/slew_rate x
  /// Ts: a larger one would be slew-limited, no longer the excitation asked for); 0 = not checked.
  double max_command_step = 0.0;

  /// Throws xystage_params::ConfigError (a std::invalid_argument) naming the fields when inconsistent.
  void validate() const;
};

/// A move as the loop plays it, immutable once built. Sample k of the move (k = 0 at the loop index where the
/// loop took it) is the approach for k < approach_samples, then the trajectory proper.
struct PreparedTrajectory {
  enum class Kind : std::uint8_t {
    kPlay,  ///< approach + trajectory proper, then hold its last point
    kHold,  ///< hold the reference the loop had when it took this object (preempt, cancel)
  };
  Kind kind = Kind::kPlay;
  Shape shape = Shape::kStep;
  std::array<ControllerMode, 2> mode{ControllerMode::kFeedback, ControllerMode::kFeedback};
  std::array<bool, 2> moving{false, false};
  AxisArray dc_gain{1.0, 1.0};  ///< m/V, static inverse for approach and holds
  std::size_t approach_samples = 0;
  std::vector<double> approach_blend;              ///< 0..1, r = r0 + blend (first - r0); r0 captured by the loop
  AxisArray first_point{};                         ///< m, first reference of the trajectory proper (moving axes)
  std::array<std::vector<double>, 2> reference;    ///< m, trajectory proper, moving axes only
  std::array<std::vector<double>, 2> feedforward;  ///< V, trajectory proper, moving axes only
  std::size_t settling_samples = 0;                ///< leading samples of the trajectory proper not in the metrics
  // Geometry for the metrics.
  AxisArray centre{};      ///< m, CIRCLE
  double radius = 0.0;     ///< m, CIRCLE
  double frequency = 0.0;  ///< Hz, periodic shapes
  std::int64_t settling_cycles = 0;
  std::size_t trailing_samples = 0;  ///< last samples of the trajectory proper not in the metrics (PATH post-view)
  // RASTER: per-line metrics over the central `line_fraction` of each trace (MoveRecord).
  int fast_axis = -1;                       ///< -1: not a raster
  std::vector<std::size_t> trace_starts;    ///< sample of the trajectory proper where each trace starts
  std::vector<std::size_t> retrace_starts;  ///< ... and each retrace
  std::size_t trace_samples = 0;            ///< samples per trace
  double line_fraction = 0.8;
  /// False for an open-loop IDENTIFY: its reference is only the static position G(0) u, which the stage does not
  /// follow above the slowest pole (2 Hz), so the goal's following-error check is off for it.
  bool follows_reference = true;
  // Trigger lines (trigger_events.h), prepared with the move: the law only looks them up.
  std::vector<std::uint8_t> events;             ///< trigger:: lines per sample of the trajectory proper (empty: none)
  double in_position_tolerance = 0.0;           ///< m, IN_POSITION tolerance of this move (0 = no IN_POSITION)
  std::uint32_t in_position_dwell_samples = 1;  ///< samples in a row within the tolerance before IN_POSITION (>= 1)
  std::string description;  ///< for logs
  /// Loop index before which the loop does not take this move (a learning pass starts where its goal fixed it);
  /// -1 = the next sample. A move offered after this index starts at once, late (start_index - start_at).
  std::int64_t start_at = -1;
  /// Hysteresis compensation of the whole command (hysteresis_compensation.h), per axis: the model's forward and
  /// inverse operators. The law passes every command of the move (feedforward + the PID's output, both in the linear
  /// plant's effective volts) through the inverse, from the approach to the end. Unset: no compensation.
  std::array<std::optional<hysteresis::CommandCompensation>, 2> command_compensation;

  std::size_t properSamples() const { return reference[moving[0] ? 0 : 1].size(); }
  std::size_t totalSamples() const { return approach_samples + properSamples(); }

  /// Set by the loop thread: index of the loop sample at which it took this object (-1 before), and the
  /// index of the first sample it no longer played because a newer object replaced it (-1 while current).
  mutable std::atomic<std::int64_t> start_index{-1};
  mutable std::atomic<std::int64_t> end_index{-1};
};

/// Quintic smooth step 0..1 over s = 0..1, zero velocity and acceleration at both ends: every move's approach.
double smoothStep(double s);

/// Samples of `seconds` at the sample period `ts`, rounded.
std::size_t samplesFor(double seconds, double ts);

/// The smooth approach every move starts with, shared by all builders: its length in samples, from
/// `request.approach_time`, or max(min_approach_time, the largest distance a moving axis has from `from` to
/// `move.first_point` / approach_speed). A builder checks the total against its cap, then fills the blend.
std::size_t approachSamples(const PreparedTrajectory& move, const TrajectoryRequest& request,
                            const TrajectorySettings& settings, const AxisArray& from);
/// Sets move->approach_samples and the quintic blend over them (all 0 when `hold_in_place`: a STEP's pre-hold).
void fillApproach(PreparedTrajectory* move, std::size_t samples, bool hold_in_place = false);

/// A hold command: the loop keeps the reference it has, in `mode`.
std::shared_ptr<PreparedTrajectory> makeHold(ControllerMode mode, const AxisArray& dc_gain);

}  // namespace xystage_control
