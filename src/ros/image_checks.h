// The runtime's camera input validation (camera_input.h) for sensor_msgs.
#pragma once

#include <string>

#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "hfr_egomotion/runtime/camera_input.h"

namespace hfr_egomotion
{
/// Returns an empty string when the pair is usable, else why not (for a throttled warning) and,
/// in `kind`, the class of the refusal (camera_input.h).
std::string checkCameraInput(const sensor_msgs::Image& img, const sensor_msgs::CameraInfo& info, PixelEncoding& enc,
                             std::string* kind = nullptr);
}  // namespace hfr_egomotion
