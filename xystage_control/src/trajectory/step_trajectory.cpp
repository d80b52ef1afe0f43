// STEP: the targets held for `duration` (default default_step_duration), after a short hold where the stage is.
#include <algorithm>

#include "refusal_text.h"
#include "xystage_control/trajectory/linear_shapes.h"

namespace xystage_control {

using refusal_text::fail;
using refusal_text::format;

bool buildStep(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not) {
  const double duration = r.duration > 0.0 ? r.duration : s.default_step_duration;
  if (duration > s.max_duration) {
    return fail(why_not, format("duration %g s", duration) + format(" is above max_duration %g s", s.max_duration));
  }
  PreparedTrajectory& t = *shape->move;
  shape->proper = std::max<std::size_t>(1, samplesFor(duration, s.sample_period));
  for (int a = 0; a < 2; ++a) {
    if (!t.moving[a]) continue;
    t.first_point[a] = r.target[a];
    t.reference[a].assign(shape->proper, r.target[a]);
  }
  shape->approach_is_hold = true;  // a step starts from where the stage is: the approach only holds
  return true;
}

}  // namespace xystage_control
