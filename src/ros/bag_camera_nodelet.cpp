// A camera from a recording, inside the nodelet manager: publishes a bag's image and
// camera_info messages at their recorded spacing (wall time), as a camera driver loaded into the
// same manager would, so that the chain receives them zero-copy instead of over TCP from
// `rosbag play`. scripts/demo measures the chain's CPU use with it; it also replays a recording
// through the chain at camera rate without the transport's cost. With ~loop_seconds it plays
// the frames forward and back for that long, restamped (scripts/soak: hours of frames from a
// short recording).
#include <time.h>

#include <atomic>
#include <map>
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
#include <std_msgs/UInt64.h>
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
/// (/camera/camera_info), ~rate (1.0), ~wait_for_subscribers_s (30), ~loop_seconds (0: the bag
/// once). Publishes the two topics under their names in the bag, first the bag's /tf_static
/// (latched: the camera's mounting, as a robot's state publisher would) and, when the bag is
/// done, its own CPU time (reading and deserialising the bag, the part a camera driver would
/// spend on its device) latched on ~cpu_seconds and the images published on ~published. With
/// ~loop_seconds > 0 the bag's image/camera_info pairs are held in memory and played forward,
/// back, forward... for that long (wall time), each a copy stamped one recorded frame interval
/// after the last, so the chain sees one continuous camera. A bag that cannot be read is
/// reported with the reason.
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
    pnh.param("loop_seconds", loop_s_, 0.0);
    if (path_.empty() || !(rate_ > 0.0) || !(wait_s_ >= 0.0) || !(loop_s_ >= 0.0))
    {
      NODELET_FATAL("BagCameraNodelet not started: ~bag must name a bag, ~rate be > 0, ~wait_for_subscribers_s >= 0 "
                    "and ~loop_seconds >= 0");
      return;
    }
    image_pub_ = nh.advertise<sensor_msgs::Image>(image_topic_, 20);
    info_pub_ = nh.advertise<sensor_msgs::CameraInfo>(info_topic_, 20);
    cpu_pub_ = pnh.advertise<std_msgs::Float64>("cpu_seconds", 1, true);
    published_pub_ = pnh.advertise<std_msgs::UInt64>("published", 1, true);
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
      const uint64_t images = loop_s_ > 0.0 ? playLooped(view) : playOnce(view);
      std_msgs::Float64 cpu;
      cpu.data = threadCpuSeconds() - cpu0;
      cpu_pub_.publish(cpu);
      std_msgs::UInt64 count;
      count.data = images;
      published_pub_.publish(count);
      NODELET_INFO_STREAM("BagCameraNodelet: published " << images << " images from " << path_ << " (" << cpu.data
                                                         << " s of CPU)");
    }
    catch (const rosbag::BagException& e)
    {
      NODELET_ERROR_STREAM("BagCameraNodelet: cannot read " << path_ << ": " << e.what());
    }
  }

  uint64_t playOnce(rosbag::View& view)
  {
    const ros::WallTime start = ros::WallTime::now();
    const ros::Time first = view.getBeginTime();
    uint64_t images = 0;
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
    return images;
  }

  uint64_t playLooped(rosbag::View& view)
  {
    std::map<ros::Time, sensor_msgs::Image::ConstPtr> images;
    std::map<ros::Time, sensor_msgs::CameraInfo::ConstPtr> infos;
    for (const rosbag::MessageInstance& m : view)
      if (const sensor_msgs::Image::ConstPtr img = m.instantiate<sensor_msgs::Image>())
        images[img->header.stamp] = img;
      else if (const sensor_msgs::CameraInfo::ConstPtr info = m.instantiate<sensor_msgs::CameraInfo>())
        infos[info->header.stamp] = info;
    std::vector<std::pair<sensor_msgs::Image::ConstPtr, sensor_msgs::CameraInfo::ConstPtr>> frames;
    for (const auto& i : images)
      if (infos.count(i.first))
        frames.emplace_back(i.second, infos[i.first]);
    if (frames.size() < 2)
    {
      NODELET_ERROR_STREAM("BagCameraNodelet: ~loop_seconds needs at least two images with their camera_info in "
                           << path_);
      return 0;
    }
    const size_t n = frames.size(), cycle = 2 * (n - 1);
    const ros::Duration period((frames.back().first->header.stamp - frames.front().first->header.stamp).toSec() /
                               static_cast<double>(n - 1));
    const ros::Time stamp0 = frames.front().first->header.stamp;
    const ros::WallTime start = ros::WallTime::now(), end = start + ros::WallDuration(loop_s_);
    uint64_t i = 0;
    for (; !stop_ && ros::ok(); ++i)
    {
      const ros::WallTime due = start + ros::WallDuration(period.toSec() * static_cast<double>(i) / rate_);
      if (due > end)
        break;
      const ros::WallDuration wait = due - ros::WallTime::now();
      if (wait > ros::WallDuration(0))
        wait.sleep();
      const size_t j = i % cycle, k = j < n ? j : cycle - j;  // forward, then back
      const ros::Time stamp = stamp0 + period * static_cast<double>(i);
      sensor_msgs::CameraInfo::Ptr info(new sensor_msgs::CameraInfo(*frames[k].second));
      sensor_msgs::Image::Ptr img(new sensor_msgs::Image(*frames[k].first));
      info->header.stamp = img->header.stamp = stamp;
      info_pub_.publish(sensor_msgs::CameraInfo::ConstPtr(info));
      image_pub_.publish(sensor_msgs::Image::ConstPtr(img));
    }
    return i;
  }

  std::string path_, image_topic_, info_topic_;
  double rate_ = 1.0, wait_s_ = 30.0, loop_s_ = 0.0;
  ros::Publisher image_pub_, info_pub_, cpu_pub_, published_pub_, tf_static_pub_;
  std::atomic<bool> stop_{ false };
  std::thread thread_;
};
}  // namespace hfr_egomotion

PLUGINLIB_EXPORT_CLASS(hfr_egomotion::BagCameraNodelet, nodelet::Nodelet)
