/// @file baselines.h
/// @brief The methods a user would otherwise pick, with the parameters the evaluation and the
/// speed benchmark use, so both compare against the same code.
///
/// Every method maps two 8-bit grey frames to the camera's motion between them, expressed as
/// T_prev_cur in the optical frame of the previous camera (rotation and position of the
/// current camera there). Methods that see no scale report a unit direction.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/evaluation/evaluation.h"

namespace hfr_egomotion
{
/// ORB (2000 features), brute-force Hamming matching with cross-check, findEssentialMat
/// (RANSAC, probability 0.999, threshold 1 px) and recoverPose: rotation and direction.
/// The features of the last frame are kept for the next pair, as a tracker would.
class OrbEssentialBaseline
{
public:
  explicit OrbEssentialBaseline(const PinholeCamera& camera, int features = 2000);
  ~OrbEssentialBaseline();
  /// Motion from the previous call's `cur` (or `prev` when `reuse` is false) to `cur`.
  PairMotion estimate(const cv::Mat& prev8, const cv::Mat& cur8, bool reuse = true);

private:
  struct State;
  std::unique_ptr<State> s_;
};

/// Least-squares fit of the basis flows to sparse or dense optical flow: Cauchy-weighted
/// IRLS (scale from the median absolute residual), with the estimator's default priors
/// as a small ridge. The approach of Roberts et al. that direct estimation replaces.
class BasisFlowFit
{
public:
  explicit BasisFlowFit(const BasisFlowField& basis);
  /// y (K) from flow vectors `flow[i]` observed at full-resolution pixels `at[i]`.
  VectorK fit(const std::vector<cv::Point2f>& at, const std::vector<cv::Point2f>& flow) const;
  const BasisFlowField& basis() const { return basis_; }

private:
  BasisFlowField basis_;
};

/// Good-features (1000 corners) tracked by pyramidal Lucas-Kanade (21×21 window, 3 levels),
/// then BasisFlowFit of the tracks: metric motion from the same basis flows.
class KltBasisBaseline
{
public:
  explicit KltBasisBaseline(const BasisFlowField& basis, int corners = 1000);
  PairMotion estimate(const cv::Mat& prev8, const cv::Mat& cur8);
  const VectorK& lastY() const { return y_; }

private:
  BasisFlowFit fit_;
  int corners_;
  VectorK y_;
  std::vector<cv::Point2f> p0_, p1_, at_, flow_;
  std::vector<uchar> status_;
  std::vector<float> err_;
};

/// Dense optical flow (OpenCV DIS, `preset` 0 = ULTRAFAST, 1 = FAST, 2 = MEDIUM) subsampled
/// every `stride` pixels, then BasisFlowFit: the dense-flow approach to the same model.
class DenseFlowBasisBaseline
{
public:
  DenseFlowBasisBaseline(const BasisFlowField& basis, int preset = 0, int stride = 8);
  ~DenseFlowBasisBaseline();
  PairMotion estimate(const cv::Mat& prev8, const cv::Mat& cur8);

private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace hfr_egomotion
