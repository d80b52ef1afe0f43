// The nominal plants and limits the tests build controllers from (config/plant.yaml, config/stage.yaml,
// config/controller.yaml), in SI units.
#pragma once

#include "xystage_control/control/feedforward.h"
#include "xystage_control/control/loop_design.h"
#include "xystage_control/control/gain_design.h"
#include "xystage_control/trajectory/trajectory.h"
#include "xystage_control/trajectory/trajectory_builder.h"

namespace xystage_control::testing {

constexpr double kTs = 50e-6;
inline xystage_driver::TransferFunction gxx() {
  return xystage_driver::TransferFunction({8.01e-6, -5.932e-1, 4.794e4, 1.307e9},
                                          {1.0, 3.206e4, 4.279e9, 2.773e13, 3.518e14});
}
inline xystage_driver::TransferFunction gyy() {
  return xystage_driver::TransferFunction({-5.221e-4, 3.847e1, -1.976e6, 3.661e10},
                                          {1.0, 4.749e4, 4.701e9, 6.341e13, 9.992e15});
}
inline TrajectoryBuilder builder(TrajectorySettings settings = TrajectorySettings{}) {
  return TrajectoryBuilder(settings, {InverseModel(gxx(), kTs), InverseModel(gyy(), kTs)});
}
/// The default gains (config/controller.yaml): PI, crossover 100 Hz, 65 deg phase margin, 0-10 V.
inline std::array<PidParameters, 2> defaultGains() {
  return defaultGainSet({gxx(), gyy()}, kTs);
}

}  // namespace xystage_control::testing
