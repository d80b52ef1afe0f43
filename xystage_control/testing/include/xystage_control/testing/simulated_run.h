// Harness (not installed): an open-loop identification run played on the ROS-free simulator
// (xystage_driver::SimulatedStage), sample-exact as the loop would play it: each cycle reads y[k], then writes
// u[k] = bias + excitation[k] on the excited axis and the bias on the other. For ident_bench and the gtests.
#pragma once

#include <array>

#include "xystage_control/identification/estimation.h"
#include "xystage_driver/simulated_stage.h"

namespace xystage_control::identification {

/// Plays `spec` on `axis` of `stage` (opened here, from its configured initial voltage) and records the run.
/// `settle_samples` are played at the bias before the excitation and not recorded.
RunRecord simulateOpenLoopRun(xystage_driver::SimulatedStage& stage, const ExcitationSpec& spec, int axis,
                              const std::array<double, 2>& bias, std::size_t settle_samples = 0);

}  // namespace xystage_control::identification
