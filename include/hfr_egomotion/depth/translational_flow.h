/// @file translational_flow.h
/// @brief The first depth stage: dense flow from the current frame to a reference frame
/// (OpenCV DIS, or TV-L1 offline), minus the rotational flow of the motion between them, leaves
/// the translational flow, which is linear in each pixel's inverse depth given the translation
/// (doc/design.md, "Dense depth"). Also the reference-frame policy: the motions of the frames
/// between the reference and the current one composed with their covariances.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include "hfr_egomotion/depth/depth_config.h"
#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/geometry.h"
#include "hfr_egomotion/runtime/gradients.h"

namespace hfr_egomotion
{
/// A camera motion with its covariance: T_ref_cur (X_ref = T X_cur, optical frames) and the
/// covariance of a left perturbation of it, T_true = exp(δ) T, δ = (v, ω) in the reference
/// camera's frame. For one frame interval this is the egomotion's CameraMotion message (the
/// covariance of log(T_prev_cur) stands for that of δ: the motion is small).
struct RelativeMotion
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Matrix6d covariance = Matrix6d::Zero();
  double dt = 0.0;     ///< seconds
  bool valid = true;   ///< false: one of the frame estimates was flagged
  int frames = 0;      ///< frame intervals composed
};

/// Appends `next` (T_a_b) to `m` (T_r_a): T_r_b = T_r_a T_a_b, Σ_rb = Σ_ra + Ad(T_r_a) Σ_ab Ad(T_r_a)ᵀ.
void composeMotion(RelativeMotion& m, const RelativeMotion& next);

/// The reference frame: its image and the motion since. When an update is due (ReferencePolicy),
/// the current frame is measured against the reference and becomes the next one.
class ReferenceChain
{
public:
  /// The new reference: its 8-bit image for the dense flow, copied.
  void start(double stamp, const cv::Mat& image8);
  /// A frame's motion from the previous frame; false (nothing changed) when its start
  /// (stamp − dt) is not the previous frame's stamp: a frame's estimate is missing, restart.
  bool add(double stamp, const RelativeMotion& frame_motion);
  bool started() const { return started_; }
  const cv::Mat& reference() const { return reference_; }
  double referenceStamp() const { return reference_stamp_; }
  double lastStamp() const { return last_stamp_; }
  /// T_ref_cur and its covariance, composed over the frames since the reference.
  const RelativeMotion& motion() const { return motion_; }
  void clear() { started_ = false; }

private:
  bool started_ = false;
  cv::Mat reference_;
  double reference_stamp_ = 0.0, last_stamp_ = 0.0;
  RelativeMotion motion_;
};

/// When the next update is due: after `reference_gap` frames, or earlier, with
/// `target_parallax_px` > 0, once the translational flow is predicted to reach that length (the
/// last update's median length, scaled by the translation since the reference against the
/// translation of that update). The gap then follows the speed, the scene's depth and the frame
/// rate, with reference_gap as the longest. With `max_update_rate` > 0 no update comes sooner than
/// 1/max_update_rate after the reference frame (to the nearest frame, a quarter of a frame's
/// interval of stamp jitter allowed), so that the CPU the map takes is bounded; until a flow has
/// been measured the first update then comes as soon as the rate allows.
class ReferencePolicy
{
public:
  explicit ReferencePolicy(const DepthConfig& config)
    : gap_(config.reference_gap), target_(config.target_parallax_px), max_rate_(config.max_update_rate)
  {
  }
  bool due(const ReferenceChain& chain) const;
  /// After an update: its translational flow's median length and its translation.
  void measured(double median_px, const RelativeMotion& motion);
  void reset() { px_per_m_ = 0.0; }

private:
  int gap_;
  double target_;
  double max_rate_;
  double px_per_m_ = 0.0;  ///< median translational flow per metre of translation, last update
};

/// Dense flow of every pixel of `cur` to `ref` (cur(x) ≈ ref(x + f(x))): DIS with the
/// configured preset and overrides, or TV-L1.
class DenseFlow
{
public:
  /// Throws std::invalid_argument on an invalid configuration.
  explicit DenseFlow(const DepthConfig& config);
  /// 8-bit images of one size; `flow` CV_32FC2.
  void compute(const cv::Mat& cur8, const cv::Mat& ref8, cv::Mat& flow);

private:
  cv::Ptr<cv::DenseOpticalFlow> impl_;
};

/// A level's blurred image (CV_32F in [0, 1]) requantised to 8 bits for the dense flow.
void toFlowImage(const cv::Mat& blurred, cv::Mat& out8);

/// What became of the pixels of one translational flow.
struct FlowCounts
{
  int pixels = 0;
  int measured = 0;      ///< a translational flow was kept
  int textureless = 0;   ///< |∇I·ê| < min_gradient: no texture along the epipolar line
  int off_epipolar = 0;  ///< the flow lies further than max_epipolar_px from its epipolar line
  int no_translation = 0;  ///< the motion has no translation: nothing to measure
  int no_match = 0;      ///< direct: no photometric match (outside the image, residual too large)
  int refined = 0;       ///< of the measured, refined along their epipolar lines (refineAlongEpipolar)
  double median_px = 0.0;  ///< median length of the measured translational flows (every 4th row and column)
};

/// The translational flow of each pixel of the current frame: its dense flow to the reference
/// frame `flow` minus the displacement that the rotation of T_ref_cur alone would give;
/// CV_32FC2 in level pixels, NaN where it is not measured (FlowCounts). `cur`: the current
/// frame's level (its gradients, intensity per pixel, test the texture along the epipolar line).
/// With `refined`, the rotation is first corrected from the flow itself where
/// max_rotation_correction_deg > 0 (the correction that brings the flow onto its epipolar lines,
/// a robust least squares over the textured pixels, at most that angle), the flow made with it,
/// and T_ref_cur so corrected written there: the map is to be updated with it.
FlowCounts translationalFlow(const cv::Mat& flow, const PyramidLevel& cur, const PinholeCamera& cam,
                             const Eigen::Isometry3d& T_ref_cur, const DepthConfig& config, cv::Mat& out,
                             Eigen::Isometry3d* refined = nullptr);

/// The translational flow `tflow` (translationalFlow's, for T_ref_cur as it corrected it) made
/// consistent with the motion: every epipolar_patch_stride pixels, a patch of
/// epipolar_patch_size² pixels of the current image `cur8` takes one inverse depth ρ, each of its
/// pixels moving to (q + ρ m) / (q₃ + ρ m₃) in the reference `ref8` (epipolar.h), started from the
/// mean of its measured pixels' and refined by epipolar_iterations Gauss-Newton steps on the
/// mean-normalised brightness difference (the current image's gradients `cur`). Each measured
/// pixel then takes the weighted mean of the inverse depths of the patches that cover it
/// (weights 1 / max(1, |brightness difference|), as DIS densifies), and its flow becomes the one
/// that inverse depth gives: on its epipolar line. Pixels without a flow stay without one; a
/// pixel that no used patch covers (a border the stride leaves, a patch that left the reference)
/// keeps its flow. Returns the number of pixels refined (0 with epipolar_iterations 0).
/// With `fitted` and epipolar_rotation_iterations > 0, the rotation of T_ref_cur is first fitted
/// on the brightness jointly with the inverse depths of patches every 2 epipolar_patch_size
/// pixels (each step's normal equations reduced over the patches; each patch weighted by its
/// RMS residual), kept if within max_rotation_correction_deg, and the refinement made with it;
/// T_ref_cur so corrected is written there (as it was otherwise): the map is to be updated with it.
int refineAlongEpipolar(const cv::Mat& cur8, const cv::Mat& ref8, const PyramidLevel& cur, const PinholeCamera& cam,
                        const Eigen::Isometry3d& T_ref_cur, const DepthConfig& config, cv::Mat& tflow,
                        Eigen::Isometry3d* fitted = nullptr);

/// A colour picture of a flow field (hue: direction, value: magnitude up to `max_px`; black
/// where NaN), CV_8UC3 BGR.
void flowToColour(const cv::Mat& flow, double max_px, cv::Mat& bgr);
}  // namespace hfr_egomotion
