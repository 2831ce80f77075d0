/// @file rectification.h
/// @brief Undistortion and rectification maps of the camera models ROS's camera_info uses,
/// built without OpenCV's calib3d (the runtime links core and imgproc only).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace hfr_egomotion
{
/// Fills CV_32FC1 maps of `size` for cv::remap: destination pixel (u, v) of the camera P (3×3
/// part of the projection) in the rectified frame reads the raw image at the distorted
/// projection, through K and D, of the ray R⁻¹ P⁻¹ (u, v, 1). D holds the plumb-bob
/// coefficients k1 k2 p1 p2 [k3] (4 or 5) or the rational-polynomial ones k1 k2 p1 p2 k3 k4 k5
/// k6 (8), as sensor_msgs/CameraInfo orders them; no coefficients mean none. The same maps as
/// cv::initUndistortRectifyMap for these models (tested against it). Throws
/// std::invalid_argument for another number of coefficients or a singular P·R.
void undistortRectifyMap(const cv::Matx33d& K, const std::vector<double>& D, const cv::Matx33d& R,
                         const cv::Matx33d& P, cv::Size size, cv::Mat& map_x, cv::Mat& map_y);
}  // namespace hfr_egomotion
