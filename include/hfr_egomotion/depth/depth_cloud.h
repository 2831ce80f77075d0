/// @file depth_cloud.h
/// @brief The confident pixels of a depth image as points of a cloud (depth/points): header
/// only and templated on the cloud, so that the depth library needs no PCL; DepthMapNodelet and
/// the benchmark instantiate it with pcl::PointCloud<pcl::PointXYZI>.
#pragma once

#include <cmath>
#include <cstdint>

#include <opencv2/core.hpp>

#include "hfr_egomotion/runtime/camera.h"

namespace hfr_egomotion
{
/// Appends one point per finite pixel of `depth` (CV_32F metres, NaN where unknown or not
/// confident) to `cloud`: x, y, z in the camera's optical frame through `cam`'s intrinsics,
/// intensity the depth's relative std from `variance` (CV_32F m²). The cloud is unorganised
/// (height 1) and dense (no NaN points).
template <class Cloud>
void appendConfidentPoints(const cv::Mat& depth, const cv::Mat& variance, const PinholeCamera& cam, Cloud& cloud)
{
  cloud.reserve(cloud.size() + static_cast<size_t>(cam.width) * cam.height / 2);
  for (int v = 0; v < depth.rows; ++v)
  {
    const float* d = depth.ptr<float>(v);
    const float* dv = variance.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u)
    {
      if (!std::isfinite(d[u]))
        continue;
      typename Cloud::PointType p;
      p.z = d[u];
      p.x = static_cast<float>((u - cam.cx) / cam.fx * d[u]);
      p.y = static_cast<float>((v - cam.cy) / cam.fy * d[u]);
      p.intensity = std::sqrt(dv[u]) / d[u];  // relative std of the depth
      cloud.push_back(p);
    }
  }
  cloud.width = static_cast<uint32_t>(cloud.size());
  cloud.height = 1;
  cloud.is_dense = true;
}
}  // namespace hfr_egomotion
