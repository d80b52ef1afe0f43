// The IDENTIFY shape (identification_trajectory.h): the goal's fields, the excitation it asks for, then the
// open- or closed-loop move that plays it.
#include "xystage_control/trajectory/identification_trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "refusal_text.h"
#include "xystage_params/config_error.h"

namespace xystage_control {
namespace {

const char* kAxisName[2] = {"x", "y"};
constexpr std::int64_t kDefaultPeriods = 5;           // played, the transient ones included
constexpr std::int64_t kDefaultTransientPeriods = 1;  // leading periods out of the metrics (and the estimation)

std::string format(const char* fmt, double a) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), fmt, a);
  return buffer;
}

std::string format2(const char* fmt, double a, double b) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), fmt, a, b);
  return buffer;
}

constexpr const char* kAmplitudeHint = "Lower excitation_amplitude to at most %.3g V";

std::shared_ptr<PreparedTrajectory> refuse(std::string* why_not, const std::string& reason) {
  if (why_not != nullptr) *why_not = reason;
  return nullptr;
}

bool fail(std::string* why_not, const std::string& reason) {
  if (why_not != nullptr) *why_not = reason;
  return false;
}

/// The shape's fields, each refusal naming the field: mode, one axis, finite numbers, no negative count or duration,
/// a known excitation with its amplitude, band and period.
bool checkIdentifyFields(const TrajectoryRequest& r, const AxisArray& from, const TrajectorySettings& s,
                         std::string* why_not) {
  const double ts = s.sample_period;
  const bool open_loop = r.mode == static_cast<int>(ControllerMode::kFeedforward);
  if (!open_loop && r.mode != static_cast<int>(ControllerMode::kFeedback) &&
      r.mode != static_cast<int>(ControllerMode::kFeedforwardFeedback)) {
    return fail(why_not, "mode " + std::to_string(r.mode) +
                             " cannot play an IDENTIFY excitation: use FEEDFORWARD=3 (open loop, V), FEEDBACK=1 or "
                             "FEEDFORWARD_FEEDBACK=2 (closed loop, m)");
  }
  if (r.axes != kAxisMaskX && r.axes != kAxisMaskY) {
    return fail(why_not, "axes " + std::to_string(r.axes) +
                             ": IDENTIFY excites exactly one axis, AXIS_X=1 or AXIS_Y=2 (the other is held)");
  }
  const std::pair<const char*, double> scalars[] = {{"excitation_amplitude", r.excitation_amplitude},
                                                    {"bias[0]", r.bias[0]},
                                                    {"bias[1]", r.bias[1]},
                                                    {"band_min", r.band_min},
                                                    {"band_max", r.band_max},
                                                    {"excitation_period", r.excitation_period},
                                                    {"crest_factor", r.crest_factor},
                                                    {"offset[0]", r.offset[0]},
                                                    {"offset[1]", r.offset[1]},
                                                    {"duration", r.duration},
                                                    {"approach_time", r.approach_time}};
  for (const auto& [name, value] : scalars) {
    if (!std::isfinite(value)) return fail(why_not, std::string(name) + " is not a finite number");
  }
  if (!std::isfinite(from[0]) || !std::isfinite(from[1])) {
    return fail(why_not, "the stage's current position is unknown (no valid sample yet)");
  }
  for (const auto& [name, value] : {std::pair<const char*, std::int64_t>{"cycles", r.cycles},
                                    std::pair<const char*, std::int64_t>{"settling_cycles", r.settling_cycles},
                                    std::pair<const char*, std::int64_t>{"seed", r.seed}}) {
    if (value < 0)
      return fail(why_not, std::string(name) + " must not be negative (got " + std::to_string(value) + ")");
  }
  for (const auto& [name, value] : {std::pair<const char*, double>{"duration", r.duration},
                                    std::pair<const char*, double>{"approach_time", r.approach_time},
                                    std::pair<const char*, double>{"crest_factor", r.crest_factor}}) {
    if (value < 0.0) return fail(why_not, std::string(name) + format(" must not be negative (got %g)", value));
  }
  if (r.excitation < 0 || r.excitation > static_cast<int>(identification::ExcitationKind::kTriangle)) {
    return fail(why_not, "excitation " + std::to_string(r.excitation) +
                             " is not a known excitation (EXCITATION_SQUARE=0, EXCITATION_SWEPT_SINE=1, "
                             "EXCITATION_MULTISINE=2, EXCITATION_PRBS=3, EXCITATION_TRIANGLE=4)");
  }
  const bool has_band = r.excitation != static_cast<int>(identification::ExcitationKind::kTriangle);
  if (!(r.excitation_amplitude > 0.0)) {
    return fail(why_not, format(open_loop ? "excitation_amplitude must be > 0 V (got %g)"
                                          : "excitation_amplitude must be > 0 m (got %g)",
                                r.excitation_amplitude));
  }
  const double nyquist = 0.5 / ts;
  if (has_band && !(r.band_min > 0.0)) return fail(why_not, format("band_min must be > 0 Hz (got %g)", r.band_min));
  if (has_band && !(r.band_max < nyquist)) {
    return fail(why_not,
                format2("band_max %g Hz must be below the Nyquist frequency %g Hz (1 / (2 Ts))", r.band_max, nyquist));
  }
  if (has_band && !(r.band_min < r.band_max)) {
    return fail(why_not, format2("band_min (%g Hz) must be below band_max (%g Hz)", r.band_min, r.band_max));
  }
  if (!(r.excitation_period > 0.0)) {
    return fail(why_not, format("excitation_period must be > 0 s (got %g)", r.excitation_period));
  }
  return true;
}

/// The driver's slew limit (max_command_step) on every change of the open-loop command: the jump from the rest at
/// the bias into the first sample, and each change from sample to sample (across periods included). The refusal
/// says which exceeds it and the amplitude that would pass: every sample scales with excitation_amplitude.
bool withinSlewLimit(const identification::Excitation& x, const TrajectoryRequest& r, const TrajectorySettings& s,
                     std::string* why_not) {
  const double limit = s.max_command_step;
  const double jump = std::abs(x.samples.front());
  double step = 0.0;
  std::size_t step_at = 0;
  for (std::size_t k = 1; k < x.samples.size(); ++k) {
    const double change = std::abs(x.samples[k] - x.samples[k - 1]);
    if (change > step) {
      step = change;
      step_at = k;
    }
  }
  if (jump <= limit && step <= limit) return true;
  const std::string passes =
      format(", above the %.4g V the driver's slew limit passes unchanged (max_command_step)", limit);
  const double worst = std::max(jump, step);
  const std::string amplitude =
      format(kAmplitudeHint, refusal_text::roundDown3(r.excitation_amplitude * limit / worst));
  if (step <= limit) {
    return fail(why_not, format("excitation_amplitude: the excitation starts %.4g V from the bias", jump) +
                             " (the jump from rest into its first sample)" + passes +
                             format("; its changes from sample to sample (up to %.4g V) pass. ", step) + amplitude +
                             ", or change the band or crest_factor, which set the first sample's share of it");
  }
  const auto kind = static_cast<identification::ExcitationKind>(r.excitation);
  const char* other =
      kind == identification::ExcitationKind::kTriangle ? ", or lengthen excitation_period"
      : kind == identification::ExcitationKind::kSweptSine || kind == identification::ExcitationKind::kMultisine
          ? ", or lower band_max"
          : " (a square or PRBS changes by twice its amplitude in one sample, at any band)";
  return fail(why_not, format("excitation_amplitude: the excitation changes by up to %.4g V per sample", step) +
                           " (into sample " + std::to_string(step_at) + " of the excitation)" + passes +
                           (jump > limit ? format("; its jump from rest into the first sample is %.4g V", jump) : "") +
                           ". " + amplitude + other);
}

/// The excitation `spec` asks for, checked as a whole (periods, duration, the generator's own rules, the driver's
/// slew limit in open loop) and generated into *x.
bool makeExcitation(const identification::ExcitationSpec& spec, const TrajectoryRequest& r, const TrajectorySettings& s,
                    bool open_loop, identification::Excitation* x, std::string* why_not) {
  if (spec.transient_periods >= spec.periods) {
    return fail(why_not, "settling_cycles (" + std::to_string(spec.transient_periods) + ") must be below cycles (" +
                             std::to_string(spec.periods) + "), or no period is left to measure");
  }
  const double excitation_time = spec.periods * r.excitation_period;
  if (excitation_time > s.max_duration) {
    return fail(why_not, format2("excitation_period x cycles = %g s is above max_duration %g s", excitation_time,
                                 s.max_duration));
  }
  // What the generator itself refuses (a period of too few samples, a band without a line, ...), named by its
  // fields; the goal's names for them are the same as the Trajectory.action comments say.
  try {
    spec.validate();
  } catch (const xystage_params::ConfigError& error) {
    return fail(why_not, std::string("excitation (amplitude = excitation_amplitude, f_min/f_max = band_min/band_max, "
                                     "period = excitation_period, periods = cycles, transient_periods = "
                                     "settling_cycles): ") +
                             error.what());
  }
  *x = identification::generateExcitation(spec);
  if (s.max_command_step > 0.0 && open_loop) return withinSlewLimit(*x, r, s, why_not);
  return true;
}

/// The move being filled: excited axis e, the other axis o, rest samples before the excitation.
struct IdentifyMove {
  PreparedTrajectory& t;
  int e, o;
  std::size_t rest, proper;
  const identification::Excitation& x;
  double x_lo, x_hi;  ///< the excitation's extremes
};

/// "" when lo .. hi (V) is inside axis a's allowed amplifier range; else the refusal naming `field`.
std::string voltageRange(const TrajectorySettings& s, int a, double lo, double hi, const char* field) {
  const double allowed_lo = s.voltage_min[a] + s.voltage_headroom, allowed_hi = s.voltage_max[a] - s.voltage_headroom;
  if (lo >= allowed_lo && hi <= allowed_hi) return "";
  return std::string(field) + " (" + kAxisName[a] + " axis) needs " + refusal_text::sided(lo, allowed_lo, allowed_hi) +
         " .. " + refusal_text::sided(hi, allowed_lo, allowed_hi) + " V" + " at the amplifier input, outside " +
         format2("%.4g .. %.4g V", allowed_lo, allowed_hi) + " (voltage_min/max and voltage_headroom)";
}

/// "" when lo .. hi (m) is inside axis a's travel; else the refusal naming `what`.
std::string travelRange(const TrajectorySettings& s, int a, double lo, double hi, const char* what) {
  if (lo >= s.travel_min[a] && hi <= s.travel_max[a]) return "";
  const double min_um = s.travel_min[a] * 1e6, max_um = s.travel_max[a] * 1e6;
  return std::string(what) + " (" + kAxisName[a] + " axis) spans " + refusal_text::sided(lo * 1e6, min_um, max_um) +
         " .. " + refusal_text::sided(hi * 1e6, min_um, max_um) + " um" + ", outside the travel " +
         format2("%.4g .. %.4g um", s.travel_min[a] * 1e6, s.travel_max[a] * 1e6);
}

bool fillOpenLoop(const IdentifyMove& m, const TrajectoryRequest& r, const TrajectorySettings& s,
                  std::string* why_not) {
  PreparedTrajectory& t = m.t;
  // ---- open loop: u = bias + e on the excited axis, u = bias on the other, both in FEEDFORWARD ----
  std::string why = voltageRange(s, m.o, r.bias[m.o], r.bias[m.o], m.o == 0 ? "bias[0]" : "bias[1]");
  if (why.empty()) why = voltageRange(s, m.e, r.bias[m.e], r.bias[m.e], m.e == 0 ? "bias[0]" : "bias[1]");
  if (why.empty()) {
    why = voltageRange(s, m.e, r.bias[m.e] + m.x_lo, r.bias[m.e] + m.x_hi,
                       m.e == 0 ? "bias[0] +- excitation_amplitude" : "bias[1] +- excitation_amplitude");
  }
  if (!why.empty()) return fail(why_not, why);
  // The position range the voltages give in steady state (DC gain x V) must be within the travel.
  for (int a = 0; a < 2; ++a) {
    const double lo = a == m.e ? r.bias[a] + m.x_lo : r.bias[a], hi = a == m.e ? r.bias[a] + m.x_hi : r.bias[a];
    const double p0 = t.dc_gain[a] * lo, p1 = t.dc_gain[a] * hi;
    why = travelRange(
        s, a, std::min(p0, p1), std::max(p0, p1),
        a == m.e ? "the expected position G(0) (bias +- excitation_amplitude)" : "the expected position G(0) bias");
    if (!why.empty()) return fail(why_not, why);
  }
  t.moving = {true, true};
  for (int a = 0; a < 2; ++a) {
    std::vector<double>& ff = t.feedforward[a];
    ff.assign(m.proper, r.bias[a]);
    if (a == m.e) {
      for (std::size_t k = 0; k < m.x.samples.size(); ++k) ff[m.rest + k] = r.bias[a] + m.x.samples[k];
    }
    t.reference[a].resize(m.proper);
    for (std::size_t k = 0; k < m.proper; ++k) t.reference[a][k] = t.dc_gain[a] * ff[k];
    t.first_point[a] = t.reference[a][0];
  }
  return true;
}

bool fillClosedLoop(const IdentifyMove& m, const TrajectoryRequest& r, const TrajectorySettings& s,
                    const std::array<InverseModel, 2>& inverse, std::string* why_not) {
  PreparedTrajectory& t = m.t;
  // ---- closed loop: r = offset + e on the excited axis; the other axis holds its reference (feedback) ----
  const std::string why =
      travelRange(s, m.e, r.offset[m.e] + m.x_lo, r.offset[m.e] + m.x_hi,
                  m.e == 0 ? "offset[0] +- excitation_amplitude" : "offset[1] +- excitation_amplitude");
  if (!why.empty()) return fail(why_not, why);
  t.moving[m.e] = true;
  std::vector<double>& ref = t.reference[m.e];
  ref.assign(m.proper, r.offset[m.e]);
  for (std::size_t k = 0; k < m.x.samples.size(); ++k) ref[m.rest + k] = r.offset[m.e] + m.x.samples[k];
  // FEEDFORWARD_FEEDBACK: the static inverse r / G(0) (an excitation is no harmonic series Eq. (40) inverts).
  std::vector<double>& ff = t.feedforward[m.e];
  ff.resize(m.proper);
  for (std::size_t k = 0; k < m.proper; ++k) ff[k] = inverse[m.e].staticInput(ref[k]);
  const auto [vlo, vhi] = std::minmax_element(ff.begin(), ff.end());
  const std::string volts = voltageRange(
      s, m.e, *vlo, *vhi, m.e == 0 ? "offset[0] +- excitation_amplitude" : "offset[1] +- excitation_amplitude");
  if (!volts.empty()) return fail(why_not, volts + " (static inverse r / G(0))");
  t.first_point[m.e] = ref[0];
  return true;
}

}  // namespace

identification::ExcitationSpec excitationSpec(const TrajectoryRequest& r, const TrajectorySettings& s) {
  identification::ExcitationSpec spec;
  spec.kind = static_cast<identification::ExcitationKind>(r.excitation);
  spec.sample_period = s.sample_period;
  spec.amplitude = r.excitation_amplitude;
  spec.f_min = r.band_min;
  spec.f_max = r.band_max;
  spec.period = r.excitation_period;
  spec.periods = static_cast<int>(r.cycles > 0 ? r.cycles : kDefaultPeriods);
  spec.transient_periods = static_cast<int>(r.settling_cycles > 0 ? r.settling_cycles : kDefaultTransientPeriods);
  spec.crest_factor = r.crest_factor;
  spec.seed = static_cast<std::uint32_t>(r.seed);
  return spec;
}

std::shared_ptr<PreparedTrajectory> buildIdentification(const TrajectoryRequest& r, const AxisArray& from,
                                                        const TrajectorySettings& s,
                                                        const std::array<InverseModel, 2>& inverse,
                                                        std::string* why_not) {
  const double ts = s.sample_period;
  if (!checkIdentifyFields(r, from, s, why_not)) return nullptr;
  const bool open_loop = r.mode == static_cast<int>(ControllerMode::kFeedforward);
  const int e = r.axes == kAxisMaskX ? 0 : 1;  // excited axis
  const identification::ExcitationSpec spec = excitationSpec(r, s);
  identification::Excitation x;
  if (!makeExcitation(spec, r, s, open_loop, &x, why_not)) return nullptr;
  const auto [x_lo, x_hi] = std::minmax_element(x.samples.begin(), x.samples.end());

  auto t = std::make_shared<PreparedTrajectory>();
  t->shape = Shape::kIdentify;
  const ControllerMode mode = static_cast<ControllerMode>(r.mode);
  t->mode = {mode, mode};
  t->dc_gain = {inverse[0].dcGain(), inverse[1].dcGain()};
  t->frequency = 1.0 / r.excitation_period;
  t->settling_cycles = spec.transient_periods;
  t->follows_reference = !open_loop;
  // The rest lets the stage settle on the working point after the approach (the slowest pole of Gxx is 79 ms).
  const std::size_t rest =
      std::max<std::size_t>(1, samplesFor(r.duration > 0.0 ? r.duration : s.min_settling_time, ts));
  const std::size_t proper = rest + x.samples.size();
  t->settling_samples = rest + static_cast<std::size_t>(spec.transient_periods) * x.period_samples;
  const IdentifyMove m{*t, e, 1 - e, rest, proper, x, *x_lo, *x_hi};
  if (!(open_loop ? fillOpenLoop(m, r, s, why_not) : fillClosedLoop(m, r, s, inverse, why_not))) return nullptr;

  // ---- the smooth approach from where the stage is, as every shape's ----
  const std::size_t approach = approachSamples(*t, r, s, from);
  if ((approach + proper) * ts > s.max_duration) {
    return refuse(why_not, format2("approach, rest and excitation would last %g s, above max_duration %g s",
                                   (approach + proper) * ts, s.max_duration));
  }
  fillApproach(t.get(), approach);
  t->description = std::string("IDENTIFY ") + identification::excitationKindName(spec.kind) + " axis=" + kAxisName[e] +
                   (open_loop ? " open loop" : " closed loop") + " samples=" + std::to_string(t->totalSamples());
  return t;
}

}  // namespace xystage_control
