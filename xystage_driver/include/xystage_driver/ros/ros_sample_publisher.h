// The drain-thread side of the driver: turns the loop's full-rate samples into ROS messages.
// Runs on the SampleLoop's drain thread (never on the loop thread); publishing is thread-safe in roscpp.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/time.h>

#include <xystage_msgs/SampleBlock.h>

#include "xystage_driver/control_law.h"
#include "xystage_driver/loop_host.h"

namespace xystage_driver {

struct PublishConfig {
  std::uint32_t samples_per_block = 200;  ///< samples in one SampleBlock
  std::uint32_t state_decimation = 100;   ///< every n-th sample becomes a StageState (200 Hz at 20 kHz)
  std::uint32_t joint_decimation = 200;   ///< every n-th sample becomes a JointState (100 Hz)
  std::uint32_t clock_decimation = 20;    ///< every n-th sample advances /clock (1 ms); 0 = no /clock
  std::string frame_id = "xystage_base";
  ros::Time time_origin;  ///< ROS time of loop time 0 (0 in lockstep: stamps = sim time)
  std::vector<std::string> aux_names;  ///< the device's auxiliary inputs (Device::auxInputs()), in Sample::aux order
  std::vector<std::string> aux_units;
};

class RosSamplePublisher final : public SampleObserver {
 public:
  /// The goal a sample belongs to (StageState.active_goal), asked of whoever knows it (the controller,
  /// through LoopRegistry::activeGoal); "" when nobody does.
  using ActiveGoalLookup = std::function<std::string(std::uint64_t index)>;

  /// Advertises state, samples, joint_states in `nh`'s namespace and /clock when clock_decimation > 0.
  RosSamplePublisher(ros::NodeHandle& nh, const PublishConfig& config, const LoopHost& loop,
                     ActiveGoalLookup active_goal);

  void onSamples(const Sample* samples, std::size_t count, std::uint64_t lost_before) override;
  /// Publish a partially filled block (on shutdown).
  void flush();
  /// While the lockstep loop pauses (nothing asks for loop time): publish the block filled so far, so that a
  /// recorder has every sample run, the latest StageState again (its stamp and index unchanged), so that
  /// state subscribers (the live view, stage_client) see the stage, and its time on /clock (the same time). A wall timer calls it; any thread.
  void publishWhilePaused();

  std::uint64_t blocksPublished() const { return blocks_; }
  std::uint32_t samplesSubscribers() const { return samples_pub_.getNumSubscribers(); }
  /// Bits OR-ed into every StageState.fault_flags from now on (fault::kControllerLost); any thread.
  void setStateFlags(std::uint32_t flags) { state_flags_.store(flags, std::memory_order_relaxed); }

 private:
  void flushBlock();  // mutex_ held
  void startBlock(const Sample& first, std::uint64_t lost_before);
  void append(const Sample& s);
  /// `goal_index`: the sample whose goal StageState.active_goal names.
  void publishState(const Sample& s, std::uint64_t goal_index);
  void publishJoints(const Sample& s);
  void publishClock(const Sample& s);

  PublishConfig config_;
  const LoopHost& loop_;
  ActiveGoalLookup active_goal_;
  ros::Publisher samples_pub_, state_pub_, joints_pub_, clock_pub_;
  std::mutex mutex_;  // the drain thread's onSamples() and publishWhilePaused()'s timer thread
  Sample latest_{};
  bool have_latest_ = false;
  xystage_msgs::SampleBlockPtr block_;
  std::uint64_t blocks_ = 0;
  std::atomic<std::uint32_t> state_flags_{0};
};

}  // namespace xystage_driver
