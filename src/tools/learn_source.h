// Recordings the learner reads: the core library's sequence folders, and rosbags with an image
// topic, camera_info and a pose source (nav_msgs/Odometry or tf).
#pragma once

#include <memory>
#include <string>

#include "cli.h"
#include "hfr_egomotion/data/sequence_io.h"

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

/// The options above from a tool's command line: --format, --fps, --image-topic, --info-topic,
/// --odom-topic, --camera-mount (learn_basis and run_sequence take them alike).
inline LearnSourceOptions learnSourceOptions(const cli::Args& args)
{
  LearnSourceOptions so;
  so.format = args.str("format", so.format);
  so.fps = args.num("fps", so.fps);
  so.image_topic = args.str("image-topic", so.image_topic);
  so.info_topic = args.str("info-topic", so.info_topic);
  so.odom_topic = args.str("odom-topic", so.odom_topic);
  so.camera_mount = args.str("camera-mount", so.camera_mount);
  return so;
}
}  // namespace hfr_egomotion
