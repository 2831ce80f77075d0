// Validation of camera input before any pixel is read: encoding allow-list, geometry and
// buffer size in 64-bit arithmetic, camera_info consistent with the image.
#pragma once

#include <string>

#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "hfr_egomotion/gradients.h"

namespace hfr_egomotion
{
/// Returns an empty string when the pair is usable, else why not (for a throttled warning).
std::string checkCameraInput(const sensor_msgs::Image& img, const sensor_msgs::CameraInfo& info, PixelEncoding& enc);
}  // namespace hfr_egomotion
