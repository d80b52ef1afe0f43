// The builder's hysteresis compensation (hysteresis_compensation.h): the Prandtl-Ishlinskii inverse in front of the
// plant, in the feedforward path. Off-line, like the rest of the builder: the loop plays the compensated array as it
// plays any feedforward.
#include <algorithm>
#include <cstdio>
#include <utility>

#include "xystage_control/trajectory/hysteresis_compensation.h"

namespace xystage_control {

namespace {
bool usesFeedforward(ControllerMode m) {
  return m == ControllerMode::kFeedforward || m == ControllerMode::kFeedforwardFeedback;
}
}  // namespace

bool compensateHysteresis(PreparedTrajectory* move,
                          const std::array<std::optional<hysteresis::HysteresisModel>, 2>& models,
                          const AxisArray& from, const TrajectorySettings& settings, std::string* why_not) {
  if (move->kind != PreparedTrajectory::Kind::kPlay || move->shape == Shape::kIdentify) return true;
  bool any = false;
  for (int a = 0; a < 2; ++a) {
    if (!models[a] || !move->moving[a] || !usesFeedforward(move->mode[a])) continue;
    hysteresis::PlaySum inverse = hysteresis::inverseOperator(*models[a]);
    // The inverse's state. The builder knows where the stage is, not the path that brought it there (the state of
    // its plays). Every state consistent with resting at v0 = from / G(0) lies within each play's band
    // [v0 - s_j, v0 + s_j]; the centre of the band is the choice with the smallest worst-case error (half the
    // band) and needs no guess of the side the stage came from. The inverse is then run over the approach's
    // reference: in FEEDBACK and FF+FB the position follows it, so the stage's own hysteresis sees these effective
    // voltages and both end the approach on the same branch; a play forgets its start once the input has moved by
    // twice its threshold in one direction, which the approach and the first period (settling cycles, >= 1 s)
    // do for every play that the motion reaches.
    const double g = move->dc_gain[a];
    inverse.settle(from[a] / g);
    for (std::size_t k = 0; k < move->approach_samples; ++k) {
      inverse.apply((from[a] + move->approach_blend[k] * (move->first_point[a] - from[a])) / g);
    }
    std::vector<double>& ff = move->feedforward[a];
    for (double& v : ff) v = inverse.apply(v);
    const auto [lo, hi] = std::minmax_element(ff.begin(), ff.end());
    const double allowed_lo = settings.voltage_min[a] + settings.voltage_headroom;
    const double allowed_hi = settings.voltage_max[a] - settings.voltage_headroom;
    if (*lo < allowed_lo || *hi > allowed_hi) {
      if (why_not != nullptr) {
        char text[320];
        std::snprintf(text, sizeof(text),
                      "%s axis: with hysteresis compensation (feedforward/hysteresis_file) this path needs %.3g .. "
                      "%.3g V at the amplifier input, outside %.3g .. %.3g V; lower the amplitude or move the centre",
                      a == 0 ? "x" : "y", *lo, *hi, allowed_lo, allowed_hi);
        *why_not = text;
      }
      return false;
    }
    any = true;
  }
  if (any) move->description += " hysteresis-compensated";
  return true;
}

}  // namespace xystage_control
