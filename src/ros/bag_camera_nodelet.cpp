// A camera from a recording, inside the nodelet manager: publishes a bag's image and
// camera_info messages at their recorded spacing (wall time), as a camera driver loaded into the
// same manager would, so that the chain receives them zero-copy instead of over TCP from
// `rosbag play`. scripts/demo measures the chain's CPU use with it; it also replays a recording
// through the chain at camera rate without the transport's cost.
#include <time.h>

#include <atomic>
#include <memory>
#include <thread>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Float64.h>
#include <tf2_msgs/TFMessage.h>

namespace hfr_egomotion
{
namespace
{
double threadCpuSeconds()
{
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
}  // namespace

/// Parameters: ~bag (path), ~image_topic (/camera/image_raw), ~info_topic
/// (/camera/camera_info), ~rate (1.0), ~wait_for_subscribers_s (30). Publishes the two topics
/// under their names in the bag, first the bag's /tf_static (latched: the camera's mounting, as
/// a robot's state publisher would) and, when the bag is done, its own CPU time (reading and
/// deserialising the bag, the part a camera driver would spend on its device) latched on
/// ~cpu_seconds. A bag that cannot be read is reported with the reason.
class BagCameraNodelet : public nodelet::Nodelet
{
public:
  ~BagCameraNodelet() override
  {
    stop_ = true;
    if (thread_.joinable())
      thread_.join();
  }

private:
  void onInit() override
  {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("bag", path_, "");
    pnh.param<std::string>("image_topic", image_topic_, "/camera/image_raw");
    pnh.param<std::string>("info_topic", info_topic_, "/camera/camera_info");
    pnh.param("rate", rate_, 1.0);
    pnh.param("wait_for_subscribers_s", wait_s_, 30.0);
    if (path_.empty() || !(rate_ > 0.0) || !(wait_s_ >= 0.0))
    {
      NODELET_FATAL("BagCameraNodelet not started: ~bag must name a bag, ~rate be > 0 and ~wait_for_subscribers_s >= 0");
      return;
    }
    image_pub_ = nh.advertise<sensor_msgs::Image>(image_topic_, 20);
    info_pub_ = nh.advertise<sensor_msgs::CameraInfo>(info_topic_, 20);
    cpu_pub_ = pnh.advertise<std_msgs::Float64>("cpu_seconds", 1, true);
    tf_static_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf_static", 1, true);
    thread_ = std::thread(&BagCameraNodelet::play, this);
  }

  void play()
  {
    try
    {
      rosbag::Bag bag(path_, rosbag::bagmode::Read);
      tf2_msgs::TFMessage mounts;  // all of the bag's static transforms in one latched message
      for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery("/tf_static")))
        if (const tf2_msgs::TFMessage::ConstPtr t = m.instantiate<tf2_msgs::TFMessage>())
          mounts.transforms.insert(mounts.transforms.end(), t->transforms.begin(), t->transforms.end());
      if (!mounts.transforms.empty())
        tf_static_pub_.publish(mounts);
      rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{ image_topic_, info_topic_ }));
      if (view.size() == 0)
      {
        NODELET_ERROR_STREAM("BagCameraNodelet: " << path_ << " has no messages on " << image_topic_ << " or "
                                                  << info_topic_);
        return;
      }
      const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(wait_s_);
      while (!stop_ && ros::ok() && image_pub_.getNumSubscribers() == 0 && ros::WallTime::now() < deadline)
        ros::WallDuration(0.05).sleep();
      const double cpu0 = threadCpuSeconds();
      const ros::WallTime start = ros::WallTime::now();
      const ros::Time first = view.getBeginTime();
      size_t images = 0;
      for (const rosbag::MessageInstance& m : view)
      {
        if (stop_ || !ros::ok())
          break;
        const ros::WallTime due = start + ros::WallDuration((m.getTime() - first).toSec() / rate_);
        const ros::WallDuration wait = due - ros::WallTime::now();
        if (wait > ros::WallDuration(0))
          wait.sleep();
        if (const sensor_msgs::Image::ConstPtr img = m.instantiate<sensor_msgs::Image>())
        {
          image_pub_.publish(img);  // the shared message itself to subscribers in this manager
          ++images;
        }
        else if (const sensor_msgs::CameraInfo::ConstPtr info = m.instantiate<sensor_msgs::CameraInfo>())
        {
          info_pub_.publish(info);
        }
      }
      std_msgs::Float64 cpu;
      cpu.data = threadCpuSeconds() - cpu0;
      cpu_pub_.publish(cpu);
      NODELET_INFO_STREAM("BagCameraNodelet: published " << images << " images from " << path_ << " (" << cpu.data
                                                         << " s of CPU)");
    }
    catch (const rosbag::BagException& e)
    {
      NODELET_ERROR_STREAM("BagCameraNodelet: cannot read " << path_ << ": " << e.what());
    }
  }

  std::string path_, image_topic_, info_topic_;
  double rate_ = 1.0, wait_s_ = 30.0;
  ros::Publisher image_pub_, info_pub_, cpu_pub_, tf_static_pub_;
  std::atomic<bool> stop_{ false };
  std::thread thread_;
};
}  // namespace hfr_egomotion

PLUGINLIB_EXPORT_CLASS(hfr_egomotion::BagCameraNodelet, nodelet::Nodelet)
