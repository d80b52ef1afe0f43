// Records topics into a rosbag without dropping any message. `rosbag record` subscribes with a fixed queue
// of 100 messages: a lockstep run publishing sample blocks at several times real time overflows it as soon as
// the machine is busy, and the bag silently loses samples. Here every subscription queue is unbounded (the
// run is finite; memory absorbs a slow disk), and ~written_end tells a client how far the samples are on disk,
// so that it stops the recorder only once everything it needs has been written.
//
// Parameters (private): ~bag (file, required; written as <bag>.active and renamed on close, like rosbag
// record), ~topics (list of topic names, resolved in this node's namespace), ~samples_topic (default
// "samples": the xystage_msgs/SampleBlock topic whose progress is published).
// Publishes ~written_end (std_msgs/UInt64, latched) and sets the parameter ~written_end (double, exact below
// 2^53) every 0.2 s: loop index one past the last sample written. Clients poll the parameter: it needs no
// connection to this (busy) node.
#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <ros/ros.h>
#include <rosbag/bag.h>
#include <std_msgs/UInt64.h>
#include <topic_tools/shape_shifter.h>
#include <xystage_msgs/SampleBlock.h>

namespace {

class LosslessRecorder {
 public:
  LosslessRecorder(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    if (!pnh.getParam("bag", bag_path_) || bag_path_.empty()) {
      throw std::runtime_error("missing required parameter " + pnh.resolveName("bag") + " (the bag file to write)");
    }
    std::vector<std::string> topics;
    if (!pnh.getParam("topics", topics) || topics.empty()) {
      throw std::runtime_error("missing required parameter " + pnh.resolveName("topics") + " (list of topics)");
    }
    samples_topic_ = nh.resolveName(pnh.param<std::string>("samples_topic", "samples"));
    bag_.open(bag_path_ + ".active", rosbag::bagmode::Write);
    for (const std::string& name : topics) {
      const std::string topic = nh.resolveName(name);
      using Event = ros::MessageEvent<topic_tools::ShapeShifter const>;
      ros::SubscribeOptions options;
      options.topic = topic;
      options.queue_size = 0;  // unbounded
      options.md5sum = ros::message_traits::md5sum<topic_tools::ShapeShifter>();
      options.datatype = ros::message_traits::datatype<topic_tools::ShapeShifter>();
      options.helper = boost::make_shared<ros::SubscriptionCallbackHelperT<const Event&>>(
          [this, topic](const Event& event) { write(topic, event); });
      options.transport_hints = ros::TransportHints().tcpNoDelay();
      subscribers_.push_back(nh.subscribe(options));
    }
    progress_ = pnh.advertise<std_msgs::UInt64>("written_end", 1, true);
    progress_param_ = pnh.resolveName("written_end");
    ros::param::set(progress_param_, 0.0);
    progress_timer_ =
        nh.createWallTimer(ros::WallDuration(0.2), [this](const ros::WallTimerEvent&) { publishProgress(); });
    ROS_INFO("recording %zu topics to %s", topics.size(), bag_path_.c_str());
  }

  ~LosslessRecorder() {
    bag_.close();
    if (std::rename((bag_path_ + ".active").c_str(), bag_path_.c_str()) != 0) {
      ROS_ERROR("could not rename %s.active to %s", bag_path_.c_str(), bag_path_.c_str());
    }
    // the log may already be down at exit: say it on stderr too
    std::fprintf(stderr, "recorder: closed %s (%llu messages, samples up to index %llu)\n", bag_path_.c_str(),
                 static_cast<unsigned long long>(messages_), static_cast<unsigned long long>(written_end_));
  }

 private:
  void write(const std::string& topic, const ros::MessageEvent<topic_tools::ShapeShifter const>& event) {
    ros::Time stamp = event.getReceiptTime();
    if (stamp < ros::TIME_MIN) stamp = ros::TIME_MIN;  // before the first /clock under sim time
    const auto& message = event.getConstMessage();
    bag_.write(topic, stamp, *message, event.getConnectionHeaderPtr());
    ++messages_;
    if (topic == samples_topic_) {
      const auto block = message->instantiate<xystage_msgs::SampleBlock>();
      if (block) written_end_ = std::max<std::uint64_t>(written_end_, block->first_index + block->count);
    }
  }

  void publishProgress() {
    std_msgs::UInt64 message;
    message.data = written_end_;
    progress_.publish(message);
    if (written_end_ != last_param_) {
      ros::param::set(progress_param_, static_cast<double>(written_end_));
      last_param_ = written_end_;
    }
  }

  std::string bag_path_;
  std::string samples_topic_;
  rosbag::Bag bag_;
  std::vector<ros::Subscriber> subscribers_;
  ros::Publisher progress_;
  ros::WallTimer progress_timer_;
  std::string progress_param_;
  std::uint64_t last_param_ = 0;
  std::uint64_t messages_ = 0;
  std::uint64_t written_end_ = 0;  // touched only by the (single) spinner thread
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "recorder");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  try {
    LosslessRecorder recorder(nh, pnh);
    ros::spin();  // one thread: callbacks (bag writes) and the progress timer never run concurrently
  } catch (const std::exception& error) {
    ROS_FATAL("recorder: %s", error.what());
    return 1;
  }
  return 0;
}
