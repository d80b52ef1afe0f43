// STAIRCASE: step_count steps of step_height from the target, each held for step_dwell.
#include "refusal_text.h"
#include "xystage_control/trajectory/linear_shapes.h"

namespace xystage_control {

using refusal_text::fail;
using refusal_text::format;

bool buildStaircase(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not) {
  if (r.step_count < 1) {
    return fail(why_not, "STAIRCASE needs step_count >= 1 (got " + std::to_string(r.step_count) + ")");
  }
  const std::size_t dwell = samplesFor(r.step_dwell, s.sample_period);
  if (dwell < 2) return fail(why_not, format("step_dwell %g s", r.step_dwell) + " is shorter than two samples");
  const double duration = (r.step_count + 1) * r.step_dwell;
  if (duration > s.max_duration) {
    return fail(why_not, format("the staircase would last %g s", duration) +
                             format(", above max_duration %g s", s.max_duration));
  }
  PreparedTrajectory& t = *shape->move;
  const std::size_t proper = dwell * static_cast<std::size_t>(r.step_count + 1);
  shape->proper = proper;
  for (int a = 0; a < 2; ++a) {
    if (!t.moving[a]) continue;
    t.first_point[a] = r.target[a];
    t.reference[a].resize(proper);
    for (std::size_t k = 0; k < proper; ++k)
      t.reference[a][k] = r.target[a] + static_cast<double>(k / dwell) * r.step_height;
  }
  return true;
}

}  // namespace xystage_control
