// What the level and periodic shapes share (linear_shapes.h): the periodic timing, then the feedforward, the checks
// on the whole move and the approach.
#include "xystage_control/trajectory/linear_shapes.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "refusal_text.h"

namespace xystage_control {

using refusal_text::fail;
using refusal_text::format;
using refusal_text::kAxisName;
using refusal_text::um;

bool setUpPeriodic(double frequency, std::int64_t harmonics_needed, const TrajectoryRequest& r,
                   const TrajectorySettings& s, LinearShape* shape, std::string* why_not) {
  PreparedTrajectory& t = *shape->move;
  if (!(frequency > 0.0))
    return fail(why_not, std::string(shapeName(t.shape)) + " needs frequency > 0 Hz (or speed > 0 m/s for CIRCLE)");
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
  t.frequency = frequency;
  const auto enough = static_cast<std::int64_t>(std::ceil(s.min_settling_time * frequency));
  t.settling_cycles =
      r.settling_cycles > 0 ? r.settling_cycles : std::max<std::int64_t>(s.default_settling_cycles, enough);
  const std::int64_t cycles = r.cycles > 0 ? r.cycles : t.settling_cycles + s.default_cycles;
  if (cycles <= t.settling_cycles) {
    return fail(why_not, "cycles (" + std::to_string(cycles) + ") must exceed settling_cycles (" +
                             std::to_string(t.settling_cycles) + "), or nothing is left to measure");
  }
  if (cycles / frequency > s.max_duration) {
    return fail(why_not, format("the move would last %g s", cycles / frequency) +
                             format(", above max_duration %g s", s.max_duration));
  }
  shape->proper = samplesFor(cycles / frequency, s.sample_period);
  t.settling_samples = samplesFor(t.settling_cycles / frequency, s.sample_period);
  return true;
}

namespace {

/// Eqs. (40)/(42) for periodic shapes, a / G(0) for levels.
void fillFeedforward(const LinearShape& shape, const std::array<InverseModel, 2>& inverse, double ts) {
  PreparedTrajectory& t = *shape.move;
  for (int a = 0; a < 2; ++a) {
    if (!t.moving[a]) continue;
    std::vector<double>& ff = t.feedforward[a];
    ff.resize(shape.proper);
    if (!shape.periodic) {
      for (std::size_t k = 0; k < shape.proper; ++k) ff[k] = inverse[a].staticInput(t.reference[a][k]);
    } else {
      const PeriodicSignal input = inverse[a].invert(shape.series[a]);
      for (std::size_t k = 0; k < shape.proper; ++k) ff[k] = input.evaluate(k * ts);
    }
  }
}

/// The travel, then the voltage the inverse model says the whole move needs.
bool withinTravelAndRange(const PreparedTrajectory& t, const TrajectorySettings& s, std::string* why_not) {
  for (int a = 0; a < 2; ++a) {
    if (!t.moving[a]) continue;
    const auto [lo, hi] = std::minmax_element(t.reference[a].begin(), t.reference[a].end());
    if (*lo < s.travel_min[a] || *hi > s.travel_max[a]) {
      return fail(why_not, std::string(kAxisName[a]) + " axis: the path spans " + um(*lo) + " .. " + um(*hi) +
                               ", outside the travel " + um(s.travel_min[a]) + " .. " + um(s.travel_max[a]));
    }
    const auto [vlo, vhi] = std::minmax_element(t.feedforward[a].begin(), t.feedforward[a].end());
    const double allowed_lo = s.voltage_min[a] + s.voltage_headroom, allowed_hi = s.voltage_max[a] - s.voltage_headroom;
    if (*vlo < allowed_lo || *vhi > allowed_hi) {
      return fail(why_not,
                  std::string(kAxisName[a]) + " axis: the inverse of the nominal model says this path needs " +
                      refusal_text::sided(*vlo, allowed_lo, allowed_hi) + " V .. " +
                      refusal_text::sided(*vhi, allowed_lo, allowed_hi) + " V at the amplifier input, outside " +
                      format("%.3g", allowed_lo) + format(" .. %.3g V", allowed_hi) +
                      "; no controller can follow it. Lower the amplitude, frequency or speed, or move the centre");
    }
  }
  return true;
}

}  // namespace

std::shared_ptr<PreparedTrajectory> finishLinearShape(const LinearShape& shape, const TrajectoryRequest& r,
                                                      const TrajectorySettings& s,
                                                      const std::array<InverseModel, 2>& inverse, const AxisArray& from,
                                                      std::string* why_not) {
  const double ts = s.sample_period;
  const std::shared_ptr<PreparedTrajectory>& t = shape.move;
  fillFeedforward(shape, inverse, ts);
  if (!withinTravelAndRange(*t, s, why_not)) return nullptr;
  // The smooth approach from where the stage is (a STEP only holds where it is first).
  const std::size_t approach = shape.approach_is_hold
                                   ? samplesFor(r.approach_time > 0.0 ? r.approach_time : s.step_pre_hold, ts)
                                   : approachSamples(*t, r, s, from);
  if ((approach + shape.proper) * ts > s.max_duration) {
    fail(why_not, format("approach and trajectory would last %g s", (approach + shape.proper) * ts) +
                      format(", above max_duration %g s", s.max_duration));
    return nullptr;
  }
  fillApproach(t.get(), approach, shape.approach_is_hold);
  t->description = std::string(shapeName(t->shape)) + " axes=" + std::to_string(r.axes) +
                   " mode=" + std::to_string(r.mode) + " samples=" + std::to_string(t->totalSamples());
  return t;
}

}  // namespace xystage_control
