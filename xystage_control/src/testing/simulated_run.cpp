#include "xystage_control/testing/simulated_run.h"

#include <stdexcept>
#include <string>

namespace xystage_control::identification {

RunRecord simulateOpenLoopRun(xystage_driver::SimulatedStage& stage, const ExcitationSpec& spec, int axis,
                              const std::array<double, 2>& bias, std::size_t settle_samples) {
  const Excitation e = generateExcitation(spec);
  std::string why;
  if (!stage.open(&why)) throw std::runtime_error("simulator: " + why);
  RunRecord run;
  run.name = std::string("simulated ") + (axis == 0 ? "x" : "y");
  run.excited_axis = axis;
  run.amplitude = spec.amplitude;
  run.bias = bias;
  run.excitation = spec;
  for (int a = 0; a < 2; ++a) {
    run.u[a].reserve(e.samples.size());
    run.y[a].reserve(e.samples.size());
  }
  xystage_driver::DeviceReading reading;
  const std::size_t total = settle_samples + e.samples.size();
  for (std::size_t k = 0; k < total; ++k) {
    stage.read(reading);
    xystage_driver::AxisArray u{bias[0], bias[1]};
    if (k >= settle_samples) u[axis] += e.samples[k - settle_samples];
    stage.write(u);
    if (k < settle_samples) continue;
    for (int a = 0; a < 2; ++a) {
      run.u[a].push_back(u[a]);
      run.y[a].push_back(reading.position[a]);
    }
  }
  return run;
}

}  // namespace xystage_control::identification
