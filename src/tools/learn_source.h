// Recordings the learner reads: the core library's sequence folders, and rosbags with an image
// topic, camera_info and a pose source (nav_msgs/Odometry or tf).
#pragma once

#include <memory>
#include <string>

#include "hfr_egomotion/sequence_io.h"

namespace hfr_egomotion
{
struct LearnSourceOptions
{
  std::string format = "render";  ///< folder format
  double fps = 30.0;              ///< folders without stamps
  std::string image_topic = "/camera/image_raw";
  std::string info_topic = "/camera/camera_info";
  std::string odom_topic = "/ground_truth/odom";  ///< or "tf"
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";
  std::string camera_mount;       ///< "F,L,U,PITCH_DEG" when the bag has no /tf_static
};

/// A bag (path ending in .bag) or a sequence folder; throws SequenceError saying what is
/// missing (topics, poses, camera_info, the camera's mounting) or corrupt.
std::unique_ptr<FrameSource> openLearnSource(const std::string& path, const LearnSourceOptions& options);
}  // namespace hfr_egomotion
