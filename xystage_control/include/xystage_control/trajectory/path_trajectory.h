// The PATH shape of the Trajectory action, and the sampled-path tail RASTER shares (raster_trajectory.h): any
// known path, sampled at Ts, with the non-causal feedforward of path_inversion.h, validated sample by sample before
// anything moves. TrajectoryBuilder::build checks the fields every shape shares and dispatches here.
//
// PATH: path_x / path_y (m) at the times path_time (s, strictly increasing; the path starts at path_time[0]),
// interpolated to the Ts grid by a clamped cubic spline with zero end slopes (C2 between the first and last
// sample, at rest at both ends). With path_time empty the values are taken as samples at Ts, played sample-exact.
// Either way the played trajectory proper is: path_preview s of rest at the first point, the path, path_postview
// s of rest at the last point; the metrics cover the path only, from path_settling_time s after its start.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "xystage_control/control/feedforward.h"
#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

/// Cubic spline through (t_i, v_i), i = 0..n-1 (t strictly increasing, n >= 2), with v'(t_0) = v'(t_{n-1}) = 0.
class ClampedCubicSpline {
 public:
  ClampedCubicSpline(std::vector<double> t, std::vector<double> v);
  double operator()(double t) const;
  /// i such that t_i <= t < t_{i+1} (clamped to the first and last segment).
  std::size_t segment(double t) const;

 private:
  std::vector<double> t_, v_, m_;  // m_: second derivatives at the knots
};

/// A path on the Ts grid (m; x, y; the path proper, no preview) and how to name a grid sample in the user's terms.
struct SampledPath {
  std::array<std::vector<double>, 2> reference;
  std::array<const char*, 2> field{"path_x", "path_y"};
  std::vector<double> user_time;  ///< the request's path_time (empty: the grid samples are the user's samples)
  double sample_period = 5e-5;
  /// The same path run `stretch` times slower, on the Ts grid, built as the user would ask for it (stretch_hint
  /// says how, with %g for the factor); empty: the grid path resampled linearly. An amplifier refusal checks the
  /// factor it names on this path.
  std::function<std::array<std::vector<double>, 2>(double stretch)> stretched;
  const char* stretch_hint = "stretch the time %g x";
  /// "sample 12 (t = 0.0006 s)" or "t = 0.21 s, between samples 3 and 4".
  std::string where(std::size_t grid_index) const;
};

/// What finishSampledPath refused, when it did, so that a caller can phrase the limit in its own terms.
enum class PathRefusal { kNone, kTravel, kSpeed, kAcceleration, kAmplifier, kLength };

std::shared_ptr<PreparedTrajectory> buildPath(const TrajectorySettings& settings,
                                              const std::array<InverseModel, 2>& inverse, const TrajectoryRequest& r,
                                              const AxisArray& from, std::string* why_not);
/// The tail both share: length cap, travel, speed, acceleration, preview / post-view rest, the inverse and its
/// amplifier range, the approach. `t` has shape, mode and moving set; the rest is filled in here.
std::shared_ptr<PreparedTrajectory> finishSampledPath(const TrajectorySettings& settings,
                                                      const std::array<InverseModel, 2>& inverse,
                                                      const TrajectoryRequest& r, const AxisArray& from,
                                                      const SampledPath& path, std::shared_ptr<PreparedTrajectory> t,
                                                      std::string* why_not, PathRefusal* refusal = nullptr);

/// Whether the feedforward of `path` (the path proper of each axis, on the Ts grid) with the preview and post-view
/// rests fits the amplifier range on every axis in `moving`: finishSampledPath's range check alone. When it does
/// not and `stretch` is given, *stretch is raised to a first-order estimate of how much slower it must run.
bool fitsAmplifier(const TrajectorySettings& settings, const std::array<InverseModel, 2>& inverse,
                   const std::array<bool, 2>& moving, const std::array<std::vector<double>, 2>& path,
                   double* stretch = nullptr);

/// Bytes the loop's copy of a move of `samples` samples costs (reference and feedforward of both axes).
inline double moveBytes(std::size_t samples) {
  return 32.0 * static_cast<double>(samples);
}

}  // namespace xystage_control
