// Configuration of the sample loop: pacing, timing, hand-off sizes, stop ramp and the safety limits.
// Plain structs; every rule on their values lives in LoopConfig::validate().
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "xystage_driver/sample.h"

namespace xystage_driver {

enum class Pacing { kRealtime, kLockstep };
/// "realtime", "lockstep"; throws std::invalid_argument naming the bad value otherwise.
Pacing parsePacing(const std::string& name);
const char* pacingName(Pacing pacing);

/// What a lockstep loop does while nothing asks for loop time (no move playing or waiting, no request, no new
/// open-loop command, no ~advance): pause = stop advancing after `lockstep_idle_tail` idle samples, so that a run is
/// a function of the seed, the configuration and the sequence of goals; run = run on at lockstep_max_speed (the
/// stage's state at a goal's start then depends on how long the client took). Real-time pacing always runs.
enum class LockstepIdle { kPause, kRun };
/// "pause", "run"; throws std::invalid_argument naming the bad value otherwise.
LockstepIdle parseLockstepIdle(const std::string& name);
const char* lockstepIdleName(LockstepIdle idle);

/// What the real-time loop does with its sample index after a cycle that ended more than a period late.
enum class MissedDeadlinePolicy {
  /// Stay on the wall-clock grid: the next cycle runs the grid slot of the time it starts, the slots that
  /// passed are skipped (counted, and flagged kSamplesSkipped on the next sample). Loop time = wall time.
  kSkip,
  /// Keep the index contiguous: the next cycle runs index + 1, so loop time falls behind wall time by one
  /// period per skipped slot.
  kContiguous,
};
/// "skip", "contiguous"; throws std::invalid_argument naming the bad value otherwise.
MissedDeadlinePolicy parseMissedDeadlinePolicy(const std::string& name);
const char* missedDeadlinePolicyName(MissedDeadlinePolicy policy);

/// What the output does once the e-stop input is asserted (ESTOP is latched in that sample either way).
enum class EStopAction {
  kHold,  ///< hold the last command written before the e-stop (the safe state's own behaviour)
  kRamp,  ///< ramp linearly to rest_voltage over stop_ramp_time, then hold there until a reset
};
/// "hold", "ramp"; throws std::invalid_argument naming the bad value otherwise.
EStopAction parseEStopAction(const std::string& name);
const char* estopActionName(EStopAction action);

/// Most large reversals the oscillation detector can be asked to count (its fixed-size history).
constexpr std::uint32_t kMaxOscillationReversals = 64;

/// Limits the safety layer enforces. SI units.
struct SafetyConfig {
  AxisArray voltage_min{0.0, 0.0};           ///< V, commands are clamped to [voltage_min, voltage_max]
  AxisArray voltage_max{10.0, 10.0};         ///< V
  double slew_rate = 2.0e4;                  ///< V/s, largest command change per second (0 = no limit)
  AxisArray position_min{-2.0e-6, -2.0e-6};  ///< m, a reading outside [min, max] is a sensor range fault
  AxisArray position_max{43.0e-6, 43.0e-6};  ///< m (41 um travel plus margin)
  std::uint32_t stuck_samples = 400;         ///< identical readings in a row ...
  double stuck_command_change = 0.2;         ///< ... while the command moved by more than this (V) = stuck sensor
  double controller_timeout = 0.0;  ///< s, an update() longer than this stalls the law (real-time pacing; 0 = off)
  /// Oscillation detector: a large reversal is the written command turning back by at least oscillation_swing
  /// after having moved at least that much the other way; oscillation_reversals of them on one axis within
  /// oscillation_window latch OSCILLATION. A 0-10 V chatter at 1 kHz trips in 5 ms; the fastest legitimate
  /// move (8 Hz circle, 16 reversals/s) makes at most 1-2 in a window.
  double oscillation_swing = 5.0;            ///< V (0 = detector off)
  std::uint32_t oscillation_reversals = 10;  ///< 2 .. kMaxOscillationReversals
  double oscillation_window = 0.05;          ///< s
  EStopAction estop_action = EStopAction::kHold;  ///< kRamp needs LoopConfig::stop_ramp_time > 0

  /// Throws xystage_params::ConfigError naming the offending field(s).
  void validate() const;
};

struct LoopConfig {
  double sample_period = 5.0e-5;  ///< s (20 kHz)
  Pacing pacing = Pacing::kLockstep;
  double lockstep_max_speed = 0.0;      ///< multiple of real time, 0 = as fast as possible
  LockstepIdle lockstep_idle = LockstepIdle::kPause;  ///< lockstep: pause or run while nothing asks for time
  /// Idle samples a pausing lockstep loop runs after the last busy one before it pauses. A goal that arrives within
  /// the tail starts at an index that depends on when it arrived; 0 = pause at once (every goal then starts where
  /// the loop paused).
  std::uint32_t lockstep_idle_tail = 0;
  std::size_t ring_capacity = 1 << 16;  ///< samples buffered between loop and drain (rounded up to 2^k)
  std::size_t drain_block = 200;        ///< largest batch handed to an observer in one call
  bool realtime_priority = true;        ///< ask for SCHED_FIFO (real-time pacing)
  int priority = 80;                    ///< SCHED_FIFO priority
  bool lock_memory = true;              ///< mlockall (real-time pacing)
  int cpu = -1;                         ///< pin the loop thread to this CPU (-1 = no pinning)
  double spin_margin = 30.0e-6;         ///< s before each deadline at which sleeping stops and spinning starts
  MissedDeadlinePolicy on_missed_deadline = MissedDeadlinePolicy::kSkip;  ///< real-time pacing only
  AxisArray initial_voltage{0.0, 0.0};  ///< V, command until someone gives another
  /// s: stop() first ramps the output linearly from the last command to rest_voltage over this time, the
  /// controller detached (a real stage is not left energised at whatever the last goal needed); 0 = stop at
  /// once and hold the last command. The ramp runs at the loop's pacing and its samples reach the observers.
  double stop_ramp_time = 0.0;
  AxisArray rest_voltage{0.0, 0.0};  ///< V, where the stop ramp leaves the output
  SafetyConfig safety;

  /// Every rule on these values. Throws xystage_params::ConfigError (a std::invalid_argument) naming the
  /// offending field(s) as paths in this struct ("spin_margin", "safety.voltage_max[1]").
  void validate() const;
};

}  // namespace xystage_driver
