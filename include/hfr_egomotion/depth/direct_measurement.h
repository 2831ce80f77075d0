/// @file direct_measurement.h
/// @brief The direct alternative to the dense flow (measurement: direct): each pixel's
/// translational flow found from its brightness alone, by a one-dimensional search and
/// Gauss-Newton steps along its epipolar line in the reference frame, starting from the depth
/// the map predicts for it. No dense flow runs; its result feeds the same per-pixel filter, with
/// a variance per pixel from the image gradient along the line (doc/depth.md, "Direct").
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "hfr_egomotion/depth/depth_config.h"
#include "hfr_egomotion/depth/translational_flow.h"
#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/gradients.h"

namespace hfr_egomotion
{
/// The translational flow of each pixel of the current frame (as translationalFlow gives it:
/// its reference-frame position minus its rotational one, CV_32FC2 in level pixels, NaN where
/// not measured) and its std along the epipolar line (`sigma_px`, CV_32F), measured directly:
/// five samples of the current blurred image along the pixel's epipolar direction, matched
/// (mean removed) against the reference blurred image `ref` (CV_32F) along the epipolar line.
/// The Jacobian is the current image's derivative along the line, so each pixel's normal
/// equation is formed once (inverse compositional) and `direct_iterations` steps cost five
/// reference samples each. A pixel starts from the displacement its inverse depth in
/// `prior_rho` (the map moved into the current frame, CV_32F, NaN: none) gives; a pixel with
/// none, or whose steps end above direct_max_residual, is searched over [−0.5,
/// direct_search_px] px in half-pixel steps first. Counts: textureless (|∇I·ê| <
/// min_gradient), no_match (outside the image, or the residual too large), no_translation.
FlowCounts directTranslationalFlow(const cv::Mat& ref, const PyramidLevel& cur, const PinholeCamera& cam,
                                   const Eigen::Isometry3d& T_ref_cur, const cv::Mat& prior_rho,
                                   const DepthConfig& config, cv::Mat& flow, cv::Mat& sigma_px);
}  // namespace hfr_egomotion
