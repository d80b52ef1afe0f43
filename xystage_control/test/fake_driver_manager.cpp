// Test fixture (tier 2): a stand-in for the driver's nodelet manager. It runs a SimulatedStage + SampleLoop in
// lockstep in this process, registers the loop in xystage_driver::LoopRegistry as "/xystage/driver", publishes
// every sample on /xystage/samples (SampleBlock), every 100th as /xystage/state (StageState, with the
// active goal asked of the controller through LoopRegistry::activeGoal) and offers a nodelet manager named /xystage/manager into which
// controller.launch loads the controller nodelet. Lets the controller's ROS wrapper be tested without the driver
// nodelet.
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nodelet/loader.h>
#include <ros/ros.h>

#include "xystage_driver/sample_loop.h"
#include "xystage_driver/simulated_stage.h"
#include "xystage_msgs/SampleBlock.h"
#include "xystage_msgs/StageState.h"

namespace {

const char* const kLoopName = "/xystage/driver";

class SamplePublisher : public xystage_driver::SampleObserver {
 public:
  SamplePublisher(ros::NodeHandle& nh, const xystage_driver::LoopHost& loop) : period_(loop.samplePeriod()) {
    pub_ = nh.advertise<xystage_msgs::SampleBlock>("samples", 1000);
    state_pub_ = nh.advertise<xystage_msgs::StageState>("state", 1000);
  }
  void onSamples(const xystage_driver::Sample* s, std::size_t n, std::uint64_t lost) override {
    xystage_msgs::SampleBlock b;
    b.header.stamp.fromSec(s[0].time);
    b.first_index = s[0].index;
    b.sample_period = period_;
    b.count = static_cast<std::uint32_t>(n);
    b.lost_before = lost;
    for (std::size_t i = 0; i < n; ++i) {
      b.reference_x.push_back(s[i].reference[0]);
      b.reference_y.push_back(s[i].reference[1]);
      b.position_x.push_back(s[i].position[0]);
      b.position_y.push_back(s[i].position[1]);
      b.command_x.push_back(s[i].command[0]);
      b.command_y.push_back(s[i].command[1]);
      b.feedforward_x.push_back(s[i].feedforward[0]);
      b.feedforward_y.push_back(s[i].feedforward[1]);
      b.mode_x.push_back(static_cast<std::uint8_t>(s[i].mode[0]));
      b.mode_y.push_back(static_cast<std::uint8_t>(s[i].mode[1]));
      b.flags.push_back(s[i].flags);
      if (s[i].index % kStateDecimation == 0) publishState(s[i]);
    }
    pub_.publish(b);
  }

 private:
  static constexpr std::uint64_t kStateDecimation = 100;  // 200 Hz at 20 kHz, as the driver's default

  void publishState(const xystage_driver::Sample& s) {
    xystage_msgs::StageState m;
    m.header.stamp.fromSec(s.time);
    m.sample_index = s.index;
    m.sample_period = period_;
    for (int a = 0; a < 2; ++a) {
      m.reference[a] = s.reference[a];
      m.position[a] = s.position[a];
      m.error[a] = s.reference[a] - s.position[a];
      m.command[a] = s.command[a];
      m.feedforward[a] = s.feedforward[a];
      m.mode[a] = static_cast<std::uint8_t>(s.mode[a]);
    }
    m.fault_flags = s.flags;
    m.active_goal = xystage_driver::LoopRegistry::instance().activeGoal(kLoopName, s.index);
    state_pub_.publish(m);
  }

  ros::Publisher pub_, state_pub_;
  double period_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "manager");  // launched as /xystage/manager
  ros::NodeHandle nh("/xystage");
  ros::NodeHandle pnh("~");
  xystage_driver::SimulatorConfig sim;
  sim.seed = static_cast<std::uint64_t>(pnh.param("seed", 1));
  sim.initial_voltage = {5.0, 5.0};
  xystage_driver::SimulatedStage stage(sim);
  std::string why;
  if (!stage.open(&why)) {
    ROS_FATAL("fake driver: %s", why.c_str());
    return 1;
  }
  xystage_driver::LoopConfig lc;
  lc.pacing = xystage_driver::Pacing::kLockstep;
  lc.lockstep_max_speed = pnh.param("lockstep_max_speed", 2.0);
  // This stand-in publishes only what samples give (no republishing while paused, no ~advance): it runs on while
  // idle, as the driver does with lockstep_idle: run, and the test reads states and samples after each result.
  lc.lockstep_idle = xystage_driver::LockstepIdle::kRun;
  lc.initial_voltage = sim.initial_voltage;
  // Owned here; the controller holds a weak handle (as with the driver nodelet).
  const auto loop = std::make_shared<xystage_driver::SampleLoop>(stage, lc);
  SamplePublisher publisher(nh, *loop);
  loop->addSampleObserver(&publisher);
  if (!loop->start(&why)) {
    ROS_FATAL("fake driver: %s", why.c_str());
    return 1;
  }
  xystage_driver::LoopRegistry::instance().add(kLoopName, loop);
  nodelet::Loader manager(pnh);  // load/unload services of a nodelet manager under /xystage/manager
  ros::AsyncSpinner spinner(4);
  spinner.start();
  ros::waitForShutdown();
  // The controller detaches itself when it is unloaded; make sure nothing is left attached.
  manager.clear();
  xystage_driver::LoopRegistry::instance().remove(kLoopName, loop.get());
  loop->removeSampleObserver(&publisher);
  loop->stop();
  return 0;
}
