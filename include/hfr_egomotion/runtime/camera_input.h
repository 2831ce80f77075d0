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

/// OpenCV's type of an image of this encoding as it lies in the message (mono16: CV_16UC1 in the
/// message's byte order; the colour encodings: 3 or 4 channels of 8 bits).
inline int encodingCvType(PixelEncoding enc)
{
  switch (enc)
  {
    case PixelEncoding::Mono8:
      return CV_8UC1;
    case PixelEncoding::Mono16:
      return CV_16UC1;
    case PixelEncoding::Bgr8:
    case PixelEncoding::Rgb8:
      return CV_8UC3;
    case PixelEncoding::Bgra8:
    case PixelEncoding::Rgba8:
      return CV_8UC4;
  }
  return CV_8UC1;
}

/// Returns an empty string when the pair is usable (and sets `enc`), else why not, for a
/// throttled warning; `kind` (when given) is then set to the class of the refusal, a short
/// fixed name for a diagnostics key: "empty encoding", "unsupported encoding", "empty image",
/// "image size" (outside 16..16384),
/// "step too small", "size over 4 GiB", "truncated data", "camera_info size mismatch",
/// "non-finite intrinsics" or "non-positive focal length".
std::string checkCameraInput(const ImageDescription& img, const IntrinsicsDescription& info, PixelEncoding& enc,
                             std::string* kind = nullptr);
}  // namespace hfr_egomotion
