#include "xystage_driver/ros/ros_sample_publisher.h"

#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <xystage_msgs/StageState.h>

#include <algorithm>
#include <utility>

#include "xystage_driver/sample.h"

namespace xystage_driver {

namespace {
// Publisher queues deep enough for seconds of full-rate data: a lockstep run must not lose a block
// in roscpp's outgoing queue (the test checks the recorded indices for gaps).
constexpr std::uint32_t kBlockQueue = 5000;
constexpr std::uint32_t kStateQueue = 1000;

/// Sample `s` is the first at or after a multiple of `decimation` (also when the loop skipped that multiple).
bool due(const Sample& s, std::uint32_t decimation) {
  if (decimation == 0) return false;
  if (s.index == 0) return true;
  const std::uint64_t previous = s.index - 1 - std::min<std::uint64_t>(s.skipped_before, s.index - 1);
  return s.index % decimation == 0 || previous / decimation != s.index / decimation;
}
}  // namespace

RosSamplePublisher::RosSamplePublisher(ros::NodeHandle& nh, const PublishConfig& config, const LoopHost& loop,
                                       ActiveGoalLookup active_goal)
    : config_(config), loop_(loop), active_goal_(std::move(active_goal)) {
  // At most kAuxInputCount names (the device's list is validated); units pad to the names.
  if (config_.aux_names.size() > static_cast<std::size_t>(kAuxInputCount)) config_.aux_names.resize(kAuxInputCount);
  config_.aux_units.resize(config_.aux_names.size());
  samples_pub_ = nh.advertise<xystage_msgs::SampleBlock>("samples", kBlockQueue);
  state_pub_ = nh.advertise<xystage_msgs::StageState>("state", kStateQueue);
  joints_pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", kStateQueue);
  if (config_.clock_decimation > 0) clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", kStateQueue);
}

void RosSamplePublisher::startBlock(const Sample& first, std::uint64_t lost_before) {
  block_.reset(new xystage_msgs::SampleBlock);
  block_->header.stamp = config_.time_origin + ros::Duration(first.time);
  block_->header.frame_id = config_.frame_id;
  block_->first_index = first.index;
  block_->sample_period = loop_.samplePeriod();
  block_->lost_before = lost_before;
  block_->skipped_before = first.skipped_before;
  const std::size_t n = config_.samples_per_block;
  for (auto* v : {&block_->reference_x, &block_->reference_y, &block_->position_x, &block_->position_y,
                  &block_->command_x, &block_->command_y, &block_->feedforward_x, &block_->feedforward_y}) {
    v->reserve(n);
  }
  block_->mode_x.reserve(n);
  block_->mode_y.reserve(n);
  block_->flags.reserve(n);
  block_->aux_names = config_.aux_names;
  block_->aux_units = config_.aux_units;
  block_->aux.reserve(n * config_.aux_names.size());
  block_->triggers.reserve(n);
}

void RosSamplePublisher::append(const Sample& s) {
  block_->reference_x.push_back(s.reference[kAxisX]);
  block_->reference_y.push_back(s.reference[kAxisY]);
  block_->position_x.push_back(s.position[kAxisX]);
  block_->position_y.push_back(s.position[kAxisY]);
  block_->command_x.push_back(s.command[kAxisX]);
  block_->command_y.push_back(s.command[kAxisY]);
  block_->feedforward_x.push_back(s.feedforward[kAxisX]);
  block_->feedforward_y.push_back(s.feedforward[kAxisY]);
  block_->mode_x.push_back(static_cast<std::uint8_t>(s.mode[kAxisX]));
  block_->mode_y.push_back(static_cast<std::uint8_t>(s.mode[kAxisY]));
  block_->flags.push_back(s.flags);
  for (std::size_t j = 0; j < config_.aux_names.size(); ++j) block_->aux.push_back(s.aux[j]);  // sample-major
  block_->triggers.push_back(s.triggers);
  block_->count = static_cast<std::uint32_t>(block_->flags.size());
}

void RosSamplePublisher::flush() {
  const std::lock_guard<std::mutex> lock(mutex_);
  flushBlock();
}

void RosSamplePublisher::publishWhilePaused() {
  const std::lock_guard<std::mutex> lock(mutex_);
  flushBlock();
  if (!have_latest_) return;
  // The sample-driven state stopped with the loop: the latest sample's state again (a message per tick), and its
  // time on /clock, so that a node started while the loop pauses has a ROS time (0 until its first /clock).
  // The goal is the one that owns the next sample: a goal that ended with the latest sample is no longer active.
  publishState(latest_, latest_.index + 1);
  if (config_.clock_decimation > 0) publishClock(latest_);
}

void RosSamplePublisher::flushBlock() {
  if (block_ && block_->count > 0) {
    samples_pub_.publish(block_);
    ++blocks_;
  }
  block_.reset();
}

void RosSamplePublisher::onSamples(const Sample* samples, std::size_t count, std::uint64_t lost_before) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (lost_before > 0) flushBlock();  // a loss ends the contiguous block; the next one reports it
  for (std::size_t i = 0; i < count; ++i) {
    const Sample& s = samples[i];
    if (s.skipped_before > 0) flushBlock();  // a skip ends the block too (a block's indices are contiguous)
    if (!block_) startBlock(s, i == 0 ? lost_before : 0);
    append(s);
    if (block_->count >= config_.samples_per_block) flushBlock();
    if (due(s, config_.state_decimation)) publishState(s, s.index);
    if (due(s, config_.joint_decimation)) publishJoints(s);
    if (due(s, config_.clock_decimation)) publishClock(s);
  }
  if (count > 0) {
    latest_ = samples[count - 1];
    have_latest_ = true;
  }
}

void RosSamplePublisher::publishState(const Sample& s, std::uint64_t goal_index) {
  xystage_msgs::StageStatePtr m(new xystage_msgs::StageState);
  m->header.stamp = config_.time_origin + ros::Duration(s.time);
  m->header.frame_id = config_.frame_id;
  m->sample_index = s.index;
  m->sample_period = loop_.samplePeriod();
  for (int a = 0; a < kAxisCount; ++a) {
    m->reference[a] = s.reference[a];
    m->position[a] = s.position[a];
    m->error[a] = s.reference[a] - s.position[a];
    m->command[a] = s.command[a];
    m->feedforward[a] = s.feedforward[a];
    m->mode[a] = static_cast<std::uint8_t>(s.mode[a]);
  }
  m->saturated[kAxisX] = (s.flags & fault::kSaturatedX) != 0;
  m->saturated[kAxisY] = (s.flags & fault::kSaturatedY) != 0;
  m->fault_flags = s.flags | state_flags_.load(std::memory_order_relaxed);
  const LoopStatistics stats = loop_.statistics();
  m->missed_deadlines = stats.missed_deadlines;
  m->lost_samples = stats.lost_samples;
  m->skipped_samples = stats.skipped_samples;
  if (active_goal_) m->active_goal = active_goal_(goal_index);
  m->aux_names = config_.aux_names;
  m->aux.assign(s.aux.begin(), s.aux.begin() + static_cast<std::ptrdiff_t>(config_.aux_names.size()));
  m->triggers = s.triggers;
  state_pub_.publish(m);
}

void RosSamplePublisher::publishJoints(const Sample& s) {
  sensor_msgs::JointStatePtr m(new sensor_msgs::JointState);
  m->header.stamp = config_.time_origin + ros::Duration(s.time);
  m->name = {"xystage_x_joint", "xystage_y_joint"};
  m->position = {s.position[kAxisX], s.position[kAxisY]};
  joints_pub_.publish(m);
}

void RosSamplePublisher::publishClock(const Sample& s) {
  if (s.index == 0) return;  // time 0 means "no time yet" to roscpp
  rosgraph_msgs::ClockPtr m(new rosgraph_msgs::Clock);
  m->clock = config_.time_origin + ros::Duration(s.time);
  clock_pub_.publish(m);
}

}  // namespace xystage_driver
