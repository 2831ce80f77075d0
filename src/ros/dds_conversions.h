// ROS 1 messages to the ROS 2 DDS samples of the Fast DDS link (the bridge nodelet, dds_play), in place: a sample's strings and
// sequences keep their capacity, so converting into a reused sample allocates nothing once the
// frame ids and the transform count have been seen.
#pragma once

#include <geometry_msgs/TwistWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include "ros2_geometry_msgs.h"
#include "ros2_nav_msgs.h"
#include "ros2_sensor_msgs.h"
#include "ros2_tf2_msgs.h"

namespace hfr_egomotion
{
namespace ros2
{
/// ROS 1 stamps are unsigned seconds; ROS 2's are int32 (valid to 2038, as ROS 2's own).
inline void convert(const std_msgs::Header& in, std_msgs::msg::Header& out)
{
  out.stamp().sec(static_cast<int32_t>(in.stamp.sec));
  out.stamp().nanosec(in.stamp.nsec);
  out.frame_id().assign(in.frame_id);
}

inline void convert(const geometry_msgs::Vector3& in, geometry_msgs::msg::Vector3& out)
{
  out.x(in.x);
  out.y(in.y);
  out.z(in.z);
}

inline void convert(const geometry_msgs::Quaternion& in, geometry_msgs::msg::Quaternion& out)
{
  out.x(in.x);
  out.y(in.y);
  out.z(in.z);
  out.w(in.w);
}

inline void convert(const geometry_msgs::TwistWithCovariance& in, geometry_msgs::msg::TwistWithCovariance& out)
{
  convert(in.twist.linear, out.twist().linear());
  convert(in.twist.angular, out.twist().angular());
  std::copy(in.covariance.begin(), in.covariance.end(), out.covariance().begin());
}

inline void convert(const geometry_msgs::TwistWithCovarianceStamped& in,
                    geometry_msgs::msg::TwistWithCovarianceStamped& out)
{
  convert(in.header, out.header());
  convert(in.twist, out.twist());
}

inline void convert(const nav_msgs::Odometry& in, nav_msgs::msg::Odometry& out)
{
  convert(in.header, out.header());
  out.child_frame_id().assign(in.child_frame_id);
  const auto& p = in.pose.pose.position;
  out.pose().pose().position().x(p.x);
  out.pose().pose().position().y(p.y);
  out.pose().pose().position().z(p.z);
  convert(in.pose.pose.orientation, out.pose().pose().orientation());
  std::copy(in.pose.covariance.begin(), in.pose.covariance.end(), out.pose().covariance().begin());
  convert(in.twist, out.twist());
}

inline void convert(const tf2_msgs::TFMessage& in, tf2_msgs::msg::TFMessage& out)
{
  out.transforms().resize(in.transforms.size());
  for (size_t i = 0; i < in.transforms.size(); ++i)
  {
    const geometry_msgs::TransformStamped& a = in.transforms[i];
    geometry_msgs::msg::TransformStamped& b = out.transforms()[i];
    convert(a.header, b.header());
    b.child_frame_id().assign(a.child_frame_id);
    convert(a.transform.translation, b.transform().translation());
    convert(a.transform.rotation, b.transform().rotation());
  }
}
inline void convert(const sensor_msgs::Image& in, sensor_msgs::msg::Image& out)
{
  convert(in.header, out.header());
  out.height(in.height);
  out.width(in.width);
  out.encoding().assign(in.encoding);
  out.is_bigendian(in.is_bigendian);
  out.step(in.step);
  out.data().assign(in.data.begin(), in.data.end());  // keeps its capacity: same size, no allocation
}
inline void convert(const sensor_msgs::CameraInfo& in, sensor_msgs::msg::CameraInfo& out)
{
  convert(in.header, out.header());
  out.height(in.height);
  out.width(in.width);
  out.distortion_model().assign(in.distortion_model);
  out.d().assign(in.D.begin(), in.D.end());
  std::copy(in.K.begin(), in.K.end(), out.k().begin());
  std::copy(in.R.begin(), in.R.end(), out.r().begin());
  std::copy(in.P.begin(), in.P.end(), out.p().begin());
  out.binning_x(in.binning_x);
  out.binning_y(in.binning_y);
  out.roi().x_offset(in.roi.x_offset);
  out.roi().y_offset(in.roi.y_offset);
  out.roi().height(in.roi.height);
  out.roi().width(in.roi.width);
  out.roi().do_rectify(in.roi.do_rectify);
}
}  // namespace ros2
}  // namespace hfr_egomotion
