/// @file inverse_depth_map.h
/// @brief The per-pixel inverse-depth Kalman filter of the dense depth stage (Matthies, Kanade
/// and Szeliski 1989): each pixel's inverse depth measured from its translational flow by least
/// squares along the flow direction the translation predicts, with a variance from the flow
/// noise and the motion's covariance; the map moved into each new frame by forward warping
/// with a z-buffer, each pixel then read back from the old map at its own position where that is
/// one surface, its variance inflated, measurements gated and fused (scalar_kalman.h, the steps
/// the estimator's per-node filter uses).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "hfr_egomotion/depth/depth_config.h"
#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/geometry.h"

namespace hfr_egomotion
{
/// One pixel's inverse depth (1/m, current frame) from its translational flow `flow` (level
/// pixels: its position in the reference frame minus where the rotation alone takes it) with
/// the variance of the flow noise `sigma_flow_px` and of the motion's covariance. T_ref_cur:
/// the motion from the current camera to the reference one. Returns false when the geometry
/// gives no answer (a point behind either camera, no translation).
struct InverseDepthMeasurement
{
  double rho = 0.0;
  double variance = 0.0;
  double flow_variance = 0.0;    ///< the part of the variance from the flow noise
  double epipolar_px = 0.0;      ///< distance of the flow from its epipolar line
};
bool measureInverseDepth(const PinholeCamera& cam, double u, double v, double flow_x, double flow_y,
                         const Eigen::Isometry3d& T_ref_cur, const Matrix6d& covariance, double sigma_flow_px,
                         InverseDepthMeasurement& out);

/// What one update did, in pixels.
struct DepthCounts
{
  int pixels = 0;
  int measurements = 0;   ///< pixels with a translational flow
  int initialised = 0;    ///< new pixels started from their measurement
  int updated = 0;        ///< measurements fused
  int gated = 0;          ///< measurements refused by the gate
  int restarted = 0;      ///< pixels started again after max_rejections refusals
  int near_focus = 0;     ///< measurements too uncertain (near the focus of expansion, too far)
  int out_of_range = 0;   ///< measurements outside [min_depth, max_depth] or behind a camera
  int with_state = 0;     ///< pixels with an inverse depth after the update
  int confident = 0;      ///< of these, known to confident_rel_std
};

/// A dense inverse-depth map in one camera's frame. Not thread-safe.
class InverseDepthMap
{
public:
  /// Throws std::invalid_argument on an invalid configuration.
  explicit InverseDepthMap(DepthConfig config);

  /// Moves the map (in the reference frame, or empty) into the current frame with T_ref_cur,
  /// inflates its variance, then fuses the measurements of `translational_flow` (CV_32FC2,
  /// NaN: none) with the motion's covariance. A camera of another size restarts the map.
  /// `sigma_px` (CV_32F, optional): each pixel's flow std instead of flow_sigma_px and flow_sigma_rel.
  DepthCounts update(const cv::Mat& translational_flow, const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur,
                     const Matrix6d& covariance, const cv::Mat& sigma_px = cv::Mat());
  /// The update's second half alone: the map is already in the current frame (predict).
  DepthCounts fuse(const cv::Mat& translational_flow, const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur,
                   const Matrix6d& covariance, const cv::Mat& sigma_px = cv::Mat());
  /// Only moves the map into the current frame (a flagged motion: nothing measured).
  void predict(const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur);
  /// Empties the map (a restart: the next update starts every pixel from its measurement).
  void reset();

  /// Per pixel of the current frame: inverse depth (1/m) and its variance, NaN without state.
  const cv::Mat& inverseDepth() const { return rho_; }
  const cv::Mat& variance() const { return var_; }
  bool empty() const { return rho_.empty(); }
  const DepthConfig& config() const { return config_; }
  /// Depth (m, CV_32FC1) of the confident pixels, NaN elsewhere (REP 118); `depth_variance`
  /// (m², optional) of every pixel with a state, NaN elsewhere.
  void depthImage(cv::Mat& depth, cv::Mat* depth_variance = nullptr) const;
  bool confident(int row, int col) const;

private:
  void move(const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur);

  DepthConfig config_;
  PinholeCamera cam_;
  cv::Mat rho_, var_;              ///< CV_32F
  cv::Mat misses_;                 ///< CV_8U: consecutive gated-out measurements
  cv::Mat rho_next_, var_next_, misses_next_;  ///< the move's target
  cv::Mat rho_prev_;                           ///< the move's source, read back at each pixel
  std::vector<float> row_rho_, row_var_;       ///< one row's measurements (fuse) or moved points (move)
  std::vector<int> move_index_;                ///< move: where each of a row's points lands
  std::vector<float> gather_u_, gather_v_, gather_k_;  ///< move: where a row's pixels read the old map
};
}  // namespace hfr_egomotion
