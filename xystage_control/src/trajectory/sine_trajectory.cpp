// SINE: offset + amplitude sin(2 pi f t) on each moving axis; its feedforward is Eq. (40), one harmonic.
#include <cmath>

#include "refusal_text.h"
#include "xystage_control/trajectory/linear_shapes.h"

namespace xystage_control {

using refusal_text::fail;

bool buildSine(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not) {
  if (!(r.amplitude > 0.0)) return fail(why_not, "SINE needs amplitude > 0 m");
  if (!setUpPeriodic(r.frequency, 1, r, s, shape, why_not)) return false;
  shape->periodic = true;
  const double ts = s.sample_period;
  PreparedTrajectory& t = *shape->move;
  for (int a = 0; a < 2; ++a) {
    if (!t.moving[a]) continue;
    shape->series[a] = PeriodicSignal{r.offset[a], {{r.frequency, r.amplitude, 0.0}}};
    t.reference[a].resize(shape->proper);
    for (std::size_t k = 0; k < shape->proper; ++k) {
      const double phase = 2.0 * M_PI * r.frequency * k * ts;
      t.reference[a][k] = r.offset[a] + r.amplitude * std::sin(phase);
    }
    t.first_point[a] = t.reference[a][0];
  }
  return true;
}

}  // namespace xystage_control
