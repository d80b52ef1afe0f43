// The paper's control experiments as TrajectoryRequests, and how its staircase figure is read off the recorded
// samples: one definition shared by control_bench (which prints them beside the paper's numbers) and the
// integration tests (which assert on them), so that both always run the same experiment. ROS-free, SI units.
#pragma once

#include <cstddef>
#include <vector>

#include "xystage_control/trajectory.h"
#include "xystage_driver/sample.h"

namespace xystage_control {

/// Table VI: a 5 um peak-to-peak sine on X at `frequency` (the paper uses 1 Hz and 10 Hz) around 20 um on both
/// axes, tracked with `mode`; cycles and settling cycles are the builder's defaults.
TrajectoryRequest paperSineRequest(double frequency, ControllerMode mode);

/// Fig. 21: the 5 um step on X from 10 um to 15 um, FEEDBACK. `hold` brings X to 10 um and rests there 0.3 s so
/// that the step starts from rest; `step` then goes to 15 um and is measured over 0.2 s.
struct StepExperiment {
  TrajectoryRequest hold;
  TrajectoryRequest step;
};
StepExperiment paperStepRequests();

/// Fig. 20: the 3 nm staircase on X, FEEDBACK: 10 steps of 3 nm held 50 ms each (1000 samples at 50 us), from 15 um.
TrajectoryRequest paperStaircaseRequest();

/// Figs. 26-27: a circle of `radius` on both axes, FF+FB, centred at (18.6, 18.3) um (5 V through G(0) on each
/// axis: the most room for the sine voltages); set either `speed` (m/s) or `frequency` (Hz), the other 0.
TrajectoryRequest paperCircleRequest(double radius, double speed, double frequency = 0.0);

/// Table V: X tracks a 26 um peak-to-peak 1 Hz sine (FF+FB) around 18 um while Y holds in closed loop, to measure
/// the closed-loop cross-coupling X -> Y.
TrajectoryRequest paperCrossCouplingRequest();

/// Peak-to-peak position of each axis over samples[first ..]: Table V's closed-loop cross-coupling is Y's over X's,
/// from `first` = the end of the approach and settling cycles. Throws std::invalid_argument when nothing is left.
AxisArray peakToPeak(const std::vector<xystage_driver::Sample>& samples, std::size_t first);

/// Mean and standard deviation of one staircase level.
struct LevelStatistics {
  double mean = 0.0;     ///< m
  double std_dev = 0.0;  ///< m
};

/// The X position over the last half of each of `levels` dwells of `dwell` samples, the first dwell starting at
/// sample `first` (the end of the approach): the half after each step's transient, where Fig. 20 reads the level.
/// Throws std::invalid_argument when `samples` ends before the last dwell or `dwell` is below 2.
std::vector<LevelStatistics> staircaseLevels(const std::vector<xystage_driver::Sample>& samples, std::size_t first,
                                             std::size_t dwell, std::size_t levels);

}  // namespace xystage_control
