// Writes rendered frames into a rosbag: sensor_msgs/Image (mono8) and CameraInfo, the depth
// image (32FC1, metres, REP 118), nav_msgs/Odometry ground truth (REP 105: pose of base_link in
// odom, twist in base_link) and the static base_link → camera transform.
#pragma once

#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/data/sequence_io.h"

namespace hfr_egomotion
{
class BagWriter
{
public:
  BagWriter(const std::string& path, const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera);
  ~BagWriter();
  /// One frame: its ground truth, 8-bit grey image and, if not empty, depth (CV_32F metres,
  /// 0 = none). `dt` is the frame interval ending at this frame (0 for the first frame).
  void write(const SequenceFrame& f, const cv::Mat& image, const cv::Mat& depth, double dt);
  /// Stamps in the bag are this offset (s) plus the sequence time: ROS time must be positive.
  static constexpr double kStampOffset = 1000.0;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
}  // namespace hfr_egomotion
