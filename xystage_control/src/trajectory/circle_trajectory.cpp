// CIRCLE: radius `amplitude` about `offset`, at `frequency` or at the tangential `speed`, counter-clockwise unless
// direction < 0; both axes, 90 degrees apart.
#include <cmath>

#include "refusal_text.h"
#include "xystage_control/trajectory/linear_shapes.h"

namespace xystage_control {

using refusal_text::fail;

bool buildCircle(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not) {
  if (!(r.amplitude > 0.0)) return fail(why_not, "CIRCLE needs amplitude (the radius) > 0 m");
  const double frequency = r.speed > 0.0 ? r.speed / (2.0 * M_PI * r.amplitude) : r.frequency;
  if (!setUpPeriodic(frequency, 1, r, s, shape, why_not)) return false;
  shape->periodic = true;
  const double ts = s.sample_period;
  const double direction = r.direction < 0 ? -1.0 : 1.0;
  PreparedTrajectory& t = *shape->move;
  t.centre = r.offset;
  t.radius = r.amplitude;
  // x = cx + r cos(phi) = cx + r sin(w t + pi/2); y = cy + r sin(direction w t): Eq. (40) per axis, 90 deg apart.
  shape->series[0] = PeriodicSignal{r.offset[0], {{frequency, r.amplitude, M_PI / 2.0}}};
  shape->series[1] = PeriodicSignal{r.offset[1], {{frequency, direction * r.amplitude, 0.0}}};
  for (int a = 0; a < 2; ++a) {
    t.reference[a].resize(shape->proper);
    for (std::size_t k = 0; k < shape->proper; ++k) t.reference[a][k] = shape->series[a].evaluate(k * ts);
    t.first_point[a] = t.reference[a][0];
  }
  return true;
}

}  // namespace xystage_control
