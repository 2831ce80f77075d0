#include "benchmark_cloud.h"

#include <memory>

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "hfr_egomotion/depth/depth_cloud.h"

namespace hfr_egomotion
{
namespace
{
using Cloud = pcl::PointCloud<pcl::PointXYZI>;

std::shared_ptr<Cloud> cloudOf(const cv::Mat& depth, const cv::Mat& variance, const PinholeCamera& cam)
{
  auto cloud = std::make_shared<Cloud>();
  appendConfidentPoints(depth, variance, cam, *cloud);
  return cloud;
}
}  // namespace

size_t benchmarkCloud(const cv::Mat& depth, const cv::Mat& variance, const PinholeCamera& cam)
{
  return cloudOf(depth, variance, cam)->size();
}

size_t benchmarkVoxelCloud(const cv::Mat& depth, const cv::Mat& variance, const PinholeCamera& cam, float leaf)
{
  const std::shared_ptr<Cloud> cloud = cloudOf(depth, variance, cam);
  pcl::VoxelGrid<pcl::PointXYZI> grid;
  grid.setInputCloud(cloud);
  grid.setLeafSize(leaf, leaf, leaf);
  Cloud filtered;
  grid.filter(filtered);
  return filtered.size();
}
}  // namespace hfr_egomotion
