// The depth map's PCL cloud for scripts/benchmark, in a translation unit of its own: PCL's
// headers are slow to compile.
#pragma once

#include <cstddef>

#include <opencv2/core.hpp>

#include "hfr_egomotion/runtime/camera.h"

namespace hfr_egomotion
{
/// Builds the cloud DepthMapNodelet publishes on depth/points (a new pcl::PointCloud<PointXYZI>
/// of the confident pixels, appendConfidentPoints); returns its points.
size_t benchmarkCloud(const cv::Mat& depth, const cv::Mat& variance, const PinholeCamera& cam);

/// The same, then PCL's VoxelGrid with `leaf` metres, as for depth/points_filtered; returns the
/// filtered cloud's points.
size_t benchmarkVoxelCloud(const cv::Mat& depth, const cv::Mat& variance, const PinholeCamera& cam, float leaf);
}  // namespace hfr_egomotion
