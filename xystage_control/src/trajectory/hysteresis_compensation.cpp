// The builder's hysteresis compensation (hysteresis_compensation.h): the Prandtl-Ishlinskii inverse in front of the
// plant. The builder hands the model's operators to the loop with the move and checks, off-line, that the
// compensated feedforward stays in the amplifier's range; the law runs the inverse on every command.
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
                          const AxisArray& from, const TrajectorySettings& settings, std::string* why_not,
                          HysteresisPath path) {
  if (move->kind != PreparedTrajectory::Kind::kPlay || move->shape == Shape::kIdentify) return true;
  bool any = false;
  for (int a = 0; a < 2; ++a) {
    if (!models[a] || !move->moving[a] || !usesFeedforward(move->mode[a])) continue;
    // The law runs the inverse, from the approach on (the approach's feedforward is compensated too, so the PID's
    // integral does not hold the hysteresis offset when the trajectory proper begins). With the inverse on the
    // feedforward alone every correction of the PID passes through the stage's hysteresis (its slope just after a
    // reversal is a0, ~0.65 of the linear plant's): a 5 Hz triangle's corners recover more slowly than on a stage
    // without hysteresis, but the smaller loop gain for small corrections also passes less sensor noise (the 10 Hz
    // sine on X is better so). kWholeCommand passes the PID's output through the inverse too.
    hysteresis::PlaySum inverse = hysteresis::inverseOperator(*models[a]);
    move->command_compensation[a] = hysteresis::CommandCompensation{hysteresis::forwardOperator(*models[a]), inverse,
                                                                    path == HysteresisPath::kWholeCommand};
    // The range check: the inverse's voltages for the feedforward alone. The loop starts the inverse from the command
    // it wrote last; here, knowing where the stage is but not the path that brought it there (the state of its
    // plays), the inverse starts centred at v0 = from / G(0): every state consistent with resting at v0 lies within
    // each play's band [v0 - s_j, v0 + s_j], and the centre has the smallest worst-case error. It is then run over
    // the approach's reference, which the loop compensates too.
    const double g = move->dc_gain[a];
    inverse.settle(from[a] / g);
    for (std::size_t k = 0; k < move->approach_samples; ++k) {
      inverse.apply((from[a] + move->approach_blend[k] * (move->first_point[a] - from[a])) / g);
    }
    std::vector<double> ff = move->feedforward[a];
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
