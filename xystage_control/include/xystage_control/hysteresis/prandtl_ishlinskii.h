// Prandtl-Ishlinskii (PI) hysteresis model of a piezo axis and its analytic inverse. ROS-free.
// The model maps the amplifier input u (V) to the "effective" voltage v (V): the voltage the LINEAR plant of
// plant.yaml would need for the same position, v = position / G(0):
//   v = a0 u + sum_i w_i F_{r_i}[u] + c,   F_r[u](k) = max(u(k) - r, min(u(k) + r, F_r[u](k - 1)))  (play operator)
// with a0 > 0, 0 < r_1 < ... < r_n (V) and w_i >= 0. Its inverse is again a PI operator, in closed form:
//   u = b0 (v - c) + sum_j b_j F_{s_j}[v - c],  s_j = a0 r_j + sum_{i<j} w_i (r_j - r_i),
//   b0 = 1 / a0,  b_j = 1 / W_j - 1 / W_{j-1} = -w_j / (W_j W_{j-1}),  W_j = a0 + sum_{i<=j} w_i
// (s_j is the model's initial loading curve at r_j, and the inverse's loading curve has slope 1 / W_j between
// s_j and s_{j+1}). Both directions are PlaySum objects: fixed-capacity arrays, apply() allocates nothing.
//
// Its own layer, below trajectory/, because TrajectoryBuilder applies the inverse; the fit and the YAML file are in
// identification/hysteresis_fit.h (the identification library, which links yaml-cpp).
#pragma once

#include <array>
#include <vector>

namespace xystage_control::hysteresis {

/// The parameters of one axis's model (SI: V). validate() names the field that is wrong.
struct HysteresisModel {
  double gain = 1.0;                ///< a0, effective V per V (> 0: the inverse exists)
  std::vector<double> thresholds;   ///< r_i, V, strictly ascending, > 0
  std::vector<double> weights;      ///< w_i, effective V per V, >= 0, one per threshold
  double offset = 0.0;              ///< c, V
  double input_min = 0.0;           ///< V, range of u the model was identified over
  double input_max = 10.0;          ///< V
  /// m/V, G(0) of the plant the model was fitted against (its effective volts are that plant's); 0 = not recorded.
  double plant_dc_gain = 0.0;

  /// Throws xystage_params::ConfigError naming "gain", "thresholds[i]", "weights[i]", "offset", "input_min" or
  /// "input_max" or "plant_dc_gain": gain > 0 and finite; 1..PlaySum::kMaxPlays thresholds, > 0, strictly ascending; as many weights,
  /// each >= 0; input_min < input_max.
  void validate() const;
};

/// y = linear (x - input_offset) + sum_j weight_j F_{threshold_j}[x - input_offset] + output_offset, stateful.
/// A forward model (input u) and an inverse (input v) are both of this form.
class PlaySum {
 public:
  static constexpr int kMaxPlays = 64;

  PlaySum() = default;
  /// thresholds >= 0 and as many weights, at most kMaxPlays (std::invalid_argument otherwise). The plays start
  /// at 0 (settle(input_offset)).
  PlaySum(double linear, const std::vector<double>& thresholds, const std::vector<double>& weights,
          double input_offset, double output_offset);

  // ---- real-time safe ----
  /// Advance every play with the input x and return the output.
  double apply(double x) noexcept;
  /// Every play's state = x - input_offset: the state of an input that has oscillated around x with a slowly
  /// decaying amplitude (the "centred", demagnetised state), on neither branch. Returns the output at x.
  double settle(double x) noexcept;

  int plays() const { return n_; }
  double linear() const { return linear_; }
  double threshold(int j) const { return threshold_[j]; }
  double weight(int j) const { return weight_[j]; }

 private:
  int n_ = 0;
  double linear_ = 1.0;
  double input_offset_ = 0.0;
  double output_offset_ = 0.0;
  std::array<double, kMaxPlays> threshold_{};
  std::array<double, kMaxPlays> weight_{};
  std::array<double, kMaxPlays> state_{};
};

/// A model's two directions, as a move hands them to the control law (trajectory.h). The law runs the inverse on the
/// feedforward (the PID's output added after it), or with `whole_command` on feedforward + the PID's output; then it
/// settles the forward at the command it wrote last to find the effective voltage the inverse starts from.
struct CommandCompensation {
  PlaySum forward;             ///< u -> v
  PlaySum inverse;             ///< v -> u
  bool whole_command = false;  ///< the PID's output passes through the inverse too
};

/// u -> v of `model` (validated: ConfigError).
PlaySum forwardOperator(const HysteresisModel& model);
/// v -> u, the closed-form inverse above (validated: ConfigError). With both settled consistently (forward
/// settled at u0, inverse at the forward's output v0) inverse.apply(forward.apply(u)) == u for every input
/// sequence, to rounding.
PlaySum inverseOperator(const HysteresisModel& model);

/// The loop width of y against x: the largest vertical gap between the ascending (x rising) and descending
/// branches, each averaged in `bins` equal bins of x over its range [min x, max x] (bins holding both branches
/// only), divided by the range of y. From sample `start` on (earlier samples: transient). 0 with no such bin.
double loopWidth(const std::vector<double>& x, const std::vector<double>& y, std::size_t start = 0, int bins = 100);

}  // namespace xystage_control::hysteresis
