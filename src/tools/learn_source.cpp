#include "learn_source.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <cv_bridge/cv_bridge.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

namespace hfr_egomotion
{
namespace
{
Eigen::Isometry3d fromMsg(const geometry_msgs::Pose& p)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  T.linear() = Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z)
                   .normalized()
                   .toRotationMatrix();
  return T;
}

Eigen::Isometry3d fromMsg(const geometry_msgs::Transform& t)
{
  geometry_msgs::Pose p;
  p.position.x = t.translation.x;
  p.position.y = t.translation.y;
  p.position.z = t.translation.z;
  p.orientation = t.rotation;
  return fromMsg(p);
}

// Images of a bag's topic with the base_link poses interpolated at their stamps.
class BagSource : public FrameSource
{
public:
  BagSource(const std::string& path, const LearnSourceOptions& o)
  {
    rosbag::Bag bag;
    try
    {
      bag.open(path, rosbag::bagmode::Read);
    }
    catch (const std::exception& e)
    {
      throw SequenceError("cannot read the bag " + path + ": " + e.what());
    }
    std::vector<StampedPose> poses;
    std::vector<double> stamps;
    std::vector<cv::Mat> images;
    bool have_info = false, have_mount = false;
    std::map<std::string, Eigen::Isometry3d> mounts;  // /tf_static children of base_link
    std::string camera_frame;
    try
    {
      rosbag::View view(bag);
      for (const rosbag::MessageInstance& m : view)
      {
        const std::string& topic = m.getTopic();
        if (topic == o.image_topic)
        {
          const sensor_msgs::Image::ConstPtr img = m.instantiate<sensor_msgs::Image>();
          if (!img)
            throw SequenceError(o.image_topic + " does not hold sensor_msgs/Image");
          try
          {
            images.push_back(cv_bridge::toCvCopy(img, "mono8")->image);
          }
          catch (const std::exception& e)
          {
            throw SequenceError("an image on " + o.image_topic + " cannot be converted to mono8: " + e.what());
          }
          stamps.push_back(img->header.stamp.toSec());
          if (camera_frame.empty())
            camera_frame = img->header.frame_id;
        }
        else if (topic == o.info_topic && !have_info)
        {
          const sensor_msgs::CameraInfo::ConstPtr ci = m.instantiate<sensor_msgs::CameraInfo>();
          if (!ci)
            throw SequenceError(o.info_topic + " does not hold sensor_msgs/CameraInfo");
          PinholeCamera& c = info_.camera;
          c.width = static_cast<int>(ci->width);
          c.height = static_cast<int>(ci->height);
          c.fx = ci->K[0];
          c.cx = ci->K[2];
          c.fy = ci->K[4];
          c.cy = ci->K[5];
          for (double d : ci->D)
            if (d != 0.0)
              throw SequenceError(o.info_topic + " has distortion coefficients: learn from rectified images");
          have_info = c.valid();
          if (!have_info)
            throw SequenceError(o.info_topic + " holds invalid intrinsics");
        }
        else if (o.odom_topic != "tf" && topic == o.odom_topic)
        {
          const nav_msgs::Odometry::ConstPtr od = m.instantiate<nav_msgs::Odometry>();
          if (!od)
            throw SequenceError(o.odom_topic + " does not hold nav_msgs/Odometry");
          poses.push_back({ od->header.stamp.toSec(), fromMsg(od->pose.pose) });
        }
        else if (topic == "/tf" || topic == "/tf_static")
        {
          const tf2_msgs::TFMessage::ConstPtr tf = m.instantiate<tf2_msgs::TFMessage>();
          if (!tf)
            continue;
          for (const auto& t : tf->transforms)
          {
            if (topic == "/tf" && o.odom_topic == "tf" && t.header.frame_id == o.odom_frame &&
                t.child_frame_id == o.base_frame)
              poses.push_back({ t.header.stamp.toSec(), fromMsg(t.transform) });
            if (topic == "/tf_static" && t.header.frame_id == o.base_frame)
              mounts[t.child_frame_id] = fromMsg(t.transform);
          }
        }
      }
    }
    catch (const rosbag::BagException& e)
    {
      throw SequenceError("the bag " + path + " is corrupt: " + e.what());
    }
    if (images.empty())
      throw SequenceError("the bag " + path + " has no images on " + o.image_topic);
    if (!have_info)
      throw SequenceError("the bag " + path + " has no camera_info on " + o.info_topic);
    if (poses.empty())
      throw SequenceError("the bag " + path + " has no poses on " +
                          (o.odom_topic == "tf" ? "/tf (" + o.odom_frame + " -> " + o.base_frame + ")" : o.odom_topic));
    if (mounts.count(camera_frame))
    {
      info_.T_base_camera = mounts[camera_frame];
      have_mount = true;
    }
    if (!o.camera_mount.empty())
    {
      double f = 0, l = 0, u = 0, p = 0;
      if (std::sscanf(o.camera_mount.c_str(), "%lf,%lf,%lf,%lf", &f, &l, &u, &p) != 4)
        throw SequenceError("--camera-mount expects F,L,U,PITCH_DEG");
      info_.T_base_camera = cameraMount(f, l, u, p * M_PI / 180.0);
      have_mount = true;
    }
    if (!have_mount)
      throw SequenceError("the bag " + path + " has no /tf_static " + o.base_frame + " -> " +
                          (camera_frame.empty() ? std::string("(camera frame)") : camera_frame) +
                          ": pass the camera's mounting (--camera-mount)");
    std::sort(poses.begin(), poses.end(), [](const StampedPose& x, const StampedPose& y) { return x.stamp < y.stamp; });
    // Each image gets the pose interpolated at its stamp; images the poses do not cover are
    // dropped (and counted).
    for (size_t i = 0; i < images.size(); ++i)
    {
      Eigen::Isometry3d T;
      if (!interpolatePose(poses, stamps[i], 0.2, T))
      {
        ++dropped_;
        continue;
      }
      if (images[i].cols != info_.camera.width || images[i].rows != info_.camera.height)
        throw SequenceError("an image on " + o.image_topic + " does not have camera_info's size");
      SequenceFrame f;
      f.index = static_cast<int>(info_.frames.size());
      f.stamp = stamps[i];
      f.T_odom_base = T;
      if (!info_.frames.empty())
        f.motion = relativeMotion(info_.frames.back().T_odom_base, T);
      info_.frames.push_back(f);
      images_.push_back(images[i]);
    }
    if (info_.frames.size() < 2)
      throw SequenceError("the poses of " + path + " cover fewer than two images (timestamps do not match: " +
                          std::to_string(dropped_) + " images without a pose)");
    const double span = info_.frames.back().stamp - info_.frames.front().stamp;
    info_.fps = span > 0.0 ? (info_.frames.size() - 1) / span : o.fps;
    info_.scene = "bag";
    info_.trajectory = path;
  }
  cv::Mat image(int k) const override { return images_.at(static_cast<size_t>(k)); }
  cv::Mat depth(int) const override { throw SequenceError("bags are read without depth"); }

private:
  std::vector<cv::Mat> images_;
  int dropped_ = 0;
};
}  // namespace

std::unique_ptr<FrameSource> openLearnSource(const std::string& path, const LearnSourceOptions& options)
{
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ".bag") == 0)
    return std::unique_ptr<FrameSource>(new BagSource(path, options));
  return openSequence(path, options.format, options.fps);
}
}  // namespace hfr_egomotion
