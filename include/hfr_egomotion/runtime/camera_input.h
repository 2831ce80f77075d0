/// @file camera_input.h
/// @brief Validation of a camera image and its intrinsics before any pixel is read, for every
/// front end (the ROS nodelet, a DDS reader): encoding allow-list, geometry and buffer size in
/// 64-bit arithmetic, intrinsics consistent with the image.
#pragma once

#include <cstdint>
#include <string>

#include "hfr_egomotion/runtime/gradients.h"

namespace hfr_egomotion
{
/// What a front end's image message says of itself (sensor_msgs/Image's fields).
struct ImageDescription
{
  std::string encoding;
  uint64_t width = 0, height = 0, step = 0;
  bool big_endian = false;
  uint64_t bytes = 0;  ///< size of the data buffer
};

/// What its camera_info says: image size and the intrinsics K.
struct IntrinsicsDescription
{
  uint64_t width = 0, height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
};

/// Returns an empty string when the pair is usable (and sets `enc`), else why not, for a
/// throttled warning; `kind` (when given) is then set to the class of the refusal, a short
/// fixed name for a diagnostics key: "empty encoding", "unsupported encoding", "empty image",
/// "image size" (outside 16..16384),
/// "step too small", "size over 4 GiB", "truncated data", "camera_info size mismatch",
/// "non-finite intrinsics" or "non-positive focal length".
std::string checkCameraInput(const ImageDescription& img, const IntrinsicsDescription& info, PixelEncoding& enc,
                             std::string* kind = nullptr);
}  // namespace hfr_egomotion
