// Writes rendered frames into a rosbag: sensor_msgs/Image (mono8) and CameraInfo, the depth
// image (32FC1, metres, REP 118), nav_msgs/Odometry ground truth (REP 105: pose of base_link in
// odom, twist in base_link) and the static base_link → camera transform.
#pragma once

#include <memory>
#include <string>

#include "hfr_egomotion/renderer.h"

namespace hfr_egomotion
{
class BagWriter
{
public:
  BagWriter(const std::string& path, const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera);
  ~BagWriter();
  /// `dt` is the frame interval ending at this frame (0 for the first frame).
  void write(const RenderedFrame& f, double dt, bool with_depth);
  /// Stamps in the bag are this offset (s) plus the sequence time: ROS time must be positive.
  static constexpr double kStampOffset = 1000.0;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
}  // namespace hfr_egomotion
