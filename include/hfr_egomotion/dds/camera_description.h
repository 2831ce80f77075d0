/// @file camera_description.h
/// @brief What a ROS 2 sensor_msgs Image and CameraInfo (the fastddsgen types of idl/) say of
/// themselves, for the runtime's checkCameraInput: the DDS front end's and its fuzz harness's one
/// reading of the samples.
#pragma once

#include "hfr_egomotion/runtime/camera_input.h"
#include "ros2_sensor_msgs.h"

namespace hfr_egomotion
{
inline ImageDescription describeImage(const sensor_msgs::msg::Image& im)
{
  ImageDescription d;
  d.encoding = im.encoding();
  d.width = im.width();
  d.height = im.height();
  d.step = im.step();
  d.big_endian = im.is_bigendian() != 0;
  d.bytes = im.data().size();
  return d;
}

inline IntrinsicsDescription describeIntrinsics(const sensor_msgs::msg::CameraInfo& in)
{
  IntrinsicsDescription k;
  k.width = in.width();
  k.height = in.height();
  k.fx = in.k()[0];
  k.fy = in.k()[4];
  k.cx = in.k()[2];
  k.cy = in.k()[5];
  return k;
}
}  // namespace hfr_egomotion
