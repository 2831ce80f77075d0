/// @file depth_evaluation.h
/// @brief Scores of a dense depth map against a ground-truth depth image.
#pragma once

#include <opencv2/core.hpp>

namespace hfr_egomotion
{
/// Ground-truth depth (CV_32F, m, 0 or NaN: none) reduced by `factor` (a power of two) to a
/// pyramid level's pixels: each level pixel the mean of its factor × factor block, 0 where the
/// block has a pixel without depth or spans more than 5% of depth (an edge, which the mean
/// would invent).
cv::Mat depthAtLevel(const cv::Mat& ground_truth, int factor);

/// Pixels within `radius` of a depth discontinuity of `ground_truth` (neighbours more than 10%
/// apart, or a neighbour without depth), CV_8U 0/255.
cv::Mat depthEdges(const cv::Mat& ground_truth, int radius);

struct DepthScore
{
  int valid = 0;                   ///< ground-truth pixels with depth
  int confident = 0;               ///< of these, with an estimate
  double confident_fraction = 0.0;
  double rel_error_median = 0.0;   ///< median |z − z_gt| / z_gt over the confident valid pixels
  double within_10pct = 0.0;       ///< share of them with max(z/z_gt, z_gt/z) < 1.1
  double rel_error_edges_median = 0.0;  ///< the median within 3 px of a discontinuity
  int edge_pixels = 0;
  double nees_mean = 0.0;          ///< mean (ρ − 1/z_gt)² / var ρ over the valid pixels with a state
  int nees_pixels = 0;
  double scale = 1.0;              ///< the factor the estimate was multiplied by
};

/// Scores `depth` (CV_32F m, NaN: no estimate) against `ground_truth` of the same size
/// (depthAtLevel). With `inverse_depth` and `inverse_variance` (CV_32F, NaN: no state) also the
/// NEES. The estimate is multiplied by `scale` first (a scale alignment; 1: none). An empty
/// estimate has no confident pixel; estimates of another size throw std::invalid_argument.
DepthScore scoreDepth(const cv::Mat& depth, const cv::Mat& ground_truth, const cv::Mat& inverse_depth = cv::Mat(),
                      const cv::Mat& inverse_variance = cv::Mat(), double scale = 1.0);

/// The median of z_gt / z over the pixels with both: the factor that aligns a monocular
/// estimate's scale with the ground truth's.
double medianScale(const cv::Mat& depth, const cv::Mat& ground_truth);
}  // namespace hfr_egomotion
