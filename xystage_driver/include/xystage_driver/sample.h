// Data that crosses the boundary between the 20 kHz loop, its control law and the non-real-time side.
// Plain structs of fixed size: copied by value, never allocated on the real-time path.
#pragma once

#include <array>
#include <cstdint>

namespace xystage_driver {

constexpr int kAxisCount = 2;
enum Axis : int { kAxisX = 0, kAxisY = 1 };

using AxisArray = std::array<double, kAxisCount>;

/// Auxiliary analog inputs (a detector, a photodiode, a lock-in output), sampled with the sensors; driver
/// ~aux_inputs names them. Values are in each input's unit (scale * volts + offset); unused entries are 0.
constexpr int kAuxInputCount = 4;
using AuxArray = std::array<double, kAuxInputCount>;

/// Trigger output lines the loop writes in the sample where the event happens; numerically identical to
/// xystage_msgs/Triggers. Logical lines: the device maps them onto its digital outputs.
namespace trigger {
constexpr std::uint32_t kNone = 0;
constexpr std::uint32_t kGoalActive = 1u << 0;  ///< high while a trajectory goal plays
constexpr std::uint32_t kInPosition = 1u << 1;  ///< high while the error is within the goal's tolerance after a move
constexpr std::uint32_t kLineStart = 1u << 2;   ///< high in the first sample of each RASTER trace
constexpr std::uint32_t kFrameStart = 1u << 3;  ///< high in the first sample of a RASTER frame
constexpr std::uint32_t kPixelClock = 1u << 4;  ///< rises at each pixel's first sample, high for its first half
constexpr int kLineCount = 5;
constexpr std::uint32_t kAll = (1u << kLineCount) - 1u;
}  // namespace trigger

/// Controller modes; numerically identical to xystage_msgs/ControllerMode.
enum class ControllerMode : std::uint8_t {
  kOff = 0,
  kFeedback = 1,
  kFeedforwardFeedback = 2,
  kFeedforward = 3,
};

/// Fault and status bits; numerically identical to xystage_msgs/FaultFlags.
namespace fault {
constexpr std::uint32_t kNone = 0;
constexpr std::uint32_t kSensorNan = 1u << 0;
constexpr std::uint32_t kSensorRange = 1u << 1;
constexpr std::uint32_t kSensorStuck = 1u << 2;
constexpr std::uint32_t kControllerStalled = 1u << 3;
constexpr std::uint32_t kCommandNan = 1u << 4;
constexpr std::uint32_t kDeviceError = 1u << 5;
constexpr std::uint32_t kOscillation = 1u << 6;  ///< sustained large command reversals (unstable loop), latched only
constexpr std::uint32_t kMasterLost = 1u << 7;   ///< the ROS master went away or forgot this node; latched by the driver
constexpr std::uint32_t kSaturatedX = 1u << 8;
constexpr std::uint32_t kSaturatedY = 1u << 9;
constexpr std::uint32_t kSlewLimited = 1u << 10;
constexpr std::uint32_t kDeadlineMissed = 1u << 11;
constexpr std::uint32_t kControllerLost = 1u << 12;  // StageState only, set by the driver nodelet (not a fault)
/// The first sample after a jump of the index to the wall-clock grid: Sample::skipped_before slots before it
/// passed without a cycle (real-time pacing with on_missed_deadline = skip; intended, not lost; not a fault).
constexpr std::uint32_t kSamplesSkipped = 1u << 13;
/// The e-stop input is asserted (a digital line or an analog threshold read every sample); latched, and a reset
/// is refused while the input stays asserted.
constexpr std::uint32_t kEStop = 1u << 14;
/// Hardware-timed sampling: this sample was taken from a backlog of board scans (the previous cycle was late;
/// Sample::skipped_before scans before it were not run). Not a fault.
constexpr std::uint32_t kScanBacklog = 1u << 15;
/// Hardware-timed sampling: the board's acquisition buffer overflowed (scans were lost).
constexpr std::uint32_t kAcquisitionOverrun = 1u << 17;
constexpr std::uint32_t kSafeState = 1u << 16;
/// Bits that are faults (put the loop into its safe state), as opposed to per-sample status.
constexpr std::uint32_t kFaultMask =
    kSensorNan | kSensorRange | kSensorStuck | kControllerStalled | kCommandNan | kDeviceError | kOscillation |
    kMasterLost | kEStop | kAcquisitionOverrun;
}  // namespace fault

/// What the loop hands to the control law each cycle.
struct Measurement {
  std::uint64_t index = 0;  ///< loop sample index, 0 at loop start
  double time = 0.0;        ///< s, loop time of this sample (index * period in lockstep)
  AxisArray position{};     ///< m, measured end-effector position
  std::uint32_t flags = 0;  ///< fault bits seen by the safety layer before the law runs
  /// Grid slots skipped just before this sample (real-time pacing after a late cycle, on_missed_deadline = skip;
  /// always 0 in lockstep): index - previous index - 1. The time since the previous sample is (1 + skipped) Ts.
  std::uint32_t skipped = 0;
  AuxArray aux{};  ///< auxiliary inputs of this sample, in their units
};

/// What the control law hands back to the loop each cycle.
struct ControlOutput {
  AxisArray reference{};    ///< m, desired position (recorded)
  AxisArray command{};      ///< V, total amplifier input voltage requested (safety layer clamps it)
  AxisArray feedforward{};  ///< V, feedforward part of command (recorded)
  std::array<ControllerMode, kAxisCount> mode{ControllerMode::kOff, ControllerMode::kOff};
  /// Status bits the law raises this sample: fault::kSaturatedX/Y while its own output sits at its limit (the
  /// loop ORs them into the sample's flags; any other bit is ignored).
  std::uint32_t flags = 0;
  /// trigger:: lines to write this sample (the loop writes them with the command; cleared in the safe state).
  std::uint32_t triggers = 0;
};

/// One full-rate record of the loop: what is published in xystage_msgs/SampleBlock.
struct Sample {
  std::uint64_t index = 0;
  double time = 0.0;        ///< s
  AxisArray reference{};    ///< m
  AxisArray position{};     ///< m
  AxisArray command{};      ///< V, after the safety layer (what was written)
  AxisArray feedforward{};  ///< V
  std::array<ControllerMode, kAxisCount> mode{ControllerMode::kOff, ControllerMode::kOff};
  std::uint32_t flags = 0;  ///< fault:: bits
  /// Indices skipped just before this one (the wall-clock grid after a late cycle; kSamplesSkipped is set
  /// when > 0). Intended gaps: a recording has index - previous index - 1 == skipped_before + lost samples.
  std::uint32_t skipped_before = 0;
  AuxArray aux{};             ///< auxiliary inputs, in their units
  std::uint32_t triggers = 0;  ///< trigger:: lines written in this sample
};

}  // namespace xystage_driver
