// TRIANGLE: offset + amplitude tri(2 pi f t) on each moving axis; its feedforward is Eq. (42), the inverse of the
// first `harmonics` odd harmonics (default default_harmonics).
#include <cmath>
#include <cstdint>

#include "refusal_text.h"
#include "xystage_control/trajectory/linear_shapes.h"

namespace xystage_control {

using refusal_text::fail;

bool buildTriangle(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not) {
  if (!(r.amplitude > 0.0)) return fail(why_not, "TRIANGLE needs amplitude > 0 m");
  const std::int64_t harmonics = r.harmonics > 0 ? r.harmonics : s.default_harmonics;
  if (!setUpPeriodic(r.frequency, harmonics, r, s, shape, why_not)) return false;
  shape->periodic = true;
  const double ts = s.sample_period;
  PreparedTrajectory& t = *shape->move;
  for (int a = 0; a < 2; ++a) {
    if (!t.moving[a]) continue;
    shape->series[a] = triangleSeries(r.offset[a], r.amplitude, r.frequency, static_cast<int>(harmonics));
    t.reference[a].resize(shape->proper);
    for (std::size_t k = 0; k < shape->proper; ++k) {
      const double phase = 2.0 * M_PI * r.frequency * k * ts;
      t.reference[a][k] = r.offset[a] + r.amplitude * unitTriangle(phase);
    }
    t.first_point[a] = t.reference[a][0];
  }
  return true;
}

}  // namespace xystage_control
