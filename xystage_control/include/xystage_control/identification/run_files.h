// The identification run files the orchestrator (stage_identify) writes and xystage_identify_fit reads. Not
// real-time, ROS-free. THE FORMAT IS FIXED (shared with the IDENTIFY goal's recorder):
//   <name>.csv   header `index,u_x,u_y,y_x,y_y` (loop sample index, V, V, m, m), closed-loop runs with `r_x,r_y`
//                (m) appended; one row per loop sample of the identification proper (no approach), index
//                contiguous, row 0 = the excitation's sample 0;
//   <name>.yaml  excited_axis: x|y, loop: open|closed, amplitude (V or m), bias: [V, V] (open loop), and
//                excitation: {kind: square|swept_sine|multisine|prbs, sample_period, amplitude, f_min, f_max,
//                period, periods, transient_periods, crest_factor, seed} (ExcitationSpec; lines_per_decade and
//                prbs_clock optional, defaults as in ExcitationSpec).
#pragma once

#include <string>

#include "xystage_control/identification/estimation.h"

namespace xystage_control::identification {

/// Reads `yaml_path` and the CSV beside it (same name, .csv). Throws std::invalid_argument naming the file and
/// the key ("run_x.yaml: excitation/f_max: ...") or the CSV line that is wrong.
RunRecord readRunFiles(const std::string& yaml_path);

/// Writes `run` as <stem>.yaml and <stem>.csv (for the benchmark and the tests; the orchestrator writes its own).
void writeRunFiles(const RunRecord& run, const std::string& stem);

}  // namespace xystage_control::identification
