/// @file learner.h
/// @brief Learning basis flows from a recording with known motion (wheel odometry, a motion
/// capture or any pose source): per grid node, robust regularised least squares of the
/// measured flow against the per-frame motion y.
///
/// Three learners share the grid and the report:
/// - `FlowBasisLearner`: dense optical flow per frame pair (OpenCV DIS by default, TV-L1
///   selectable), reduced to the grid nodes by the median over each node's cell, then per node
///   a Cauchy-weighted ridge regression of flow on y over all pairs.
/// - `GradientBasisLearner`: no optical flow at all. Brightness constancy Dt + ∇I·W y = 0 is
///   linear in W for known y, so each pixel adds one equation on the W of its nearest node
///   (W constant over a node's cell), at a pyramid level where the residual flow after the
///   known rotational flow is small.
/// - `CombinedBasisLearner`: both on the same pairs, their per-node maps averaged.
///
/// By default the camera-rotation part of the flow stays analytic (exact given the intrinsics)
/// and is subtracted first; what is learned per node is the 2×3 map from the camera's
/// translation (optical frame) to the remaining flow, the scene-dependent part. Each output
/// DOF's basis follows through the adjoint of the mounting, so the rotational DOF of a camera
/// mounted off the rotation axis (the lever arm) get their scene-dependent part too, and a
/// camera at base_link's origin keeps its rotational bases exactly analytic. Nodes with
/// too few textured samples are filled from their neighbours and counted. The learned field
/// carries per-node relative variances of the translational flow (learning residuals), which
/// the estimator adds to Σu.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/geometry.h"

namespace hfr_egomotion
{
class LearnerError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

struct LearnerConfig
{
  std::vector<Dof> dofs = allDofs();  ///< DOF of the output basis
  bool learn_rotation = false;        ///< also learn the rotational DOF (default: analytic)
  int grid_cols = 32;                 ///< learning grid nodes (the paper's 32×32)
  int grid_rows = 32;
  std::string flow = "dis";           ///< "dis" (DIS, MEDIUM preset) or "tvl1"
  double ridge = 1e-6;                ///< ridge on W, relative to the mean motion power
  /// A learned DOF whose RMS per-frame motion is below this (m or rad) cannot be learned.
  double min_excitation_translation = 1e-4;
  double min_excitation_rotation = 1e-4;
  double min_texture = 2.0 / 255.0;   ///< mean |∇I| of a node's cell below which it is skipped
  int min_samples = 10;               ///< pairs a node needs; fewer: filled from neighbours
  int gradient_level = 1;             ///< pyramid level of the gradient learner
};

/// What learning did, written next to the basis file.
struct LearnReport
{
  int pairs = 0;                       ///< frame pairs used
  std::vector<std::string> learned;    ///< DOF names learned (others analytic)
  std::vector<double> excitation;      ///< RMS per-frame motion of each learned DOF
  double residual_rms = 0.0;           ///< RMS residual after the fit (px of flow, or intensity
                                       ///< for the gradient learner: see residual_unit)
  std::string residual_unit;
  int nodes = 0;
  int nodes_filled = 0;                ///< nodes filled from neighbours
  std::string method;                  ///< "dense flow (DIS)", …
  std::string text() const;            ///< human-readable report
};

/// Common part: the grid, the per-pair samples and the per-node solve.
class BasisLearnerBase
{
public:
  BasisLearnerBase(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera, LearnerConfig config);
  virtual ~BasisLearnerBase() = default;
  const LearnerConfig& config() const { return config_; }
  int pairs() const { return static_cast<int>(ys_.size()); }
  /// Adds the frame pair (prev, cur), 8-bit grey, with base_link's per-frame motion (6 DOF).
  virtual void addPair(const cv::Mat& prev8, const cv::Mat& cur8, const Vector6d& motion) = 0;
  /// Solves and returns the basis (analytic rotation unless learned); throws LearnerError when
  /// a DOF has no excitation or too few pairs were added.
  BasisFlowField finish(const std::string& provenance, LearnReport& report) const;

protected:
  /// Camera-rotation flow of the motion at full-resolution pixel (x, y) (zero when rotation is learned).
  Eigen::Vector2d knownFlow(double x, double y, const Vector6d& motion) const;
  /// The regressors of a pair: the camera's translation per frame (optical frame), or its
  /// whole twist when rotation is learned too.
  VectorK learnedMotion(const Vector6d& motion) const;
  Vector6d cameraTwist(const Vector6d& motion) const;
  virtual void solveNodes(std::vector<Eigen::MatrixXd>& W, std::vector<int>& count, std::vector<double>& rms,
                          double ridge) const = 0;
  double nodeX(int i) const;
  double nodeY(int j) const;

  PinholeCamera camera_;
  Eigen::Isometry3d T_base_camera_;
  LearnerConfig config_;
  BasisFlowField analytic_;            ///< camera-rotation flows on the learning grid (scene at infinity)
  BasisFlowField camera_rot_;          ///< flows of the camera's own rotation (optical axes)
  int regressors_ = 3;
  std::vector<int> learned_;           ///< output DOF with a learned part (indices into config_.dofs)
  std::vector<Vector6d> ys_;
  std::string residual_unit_;          ///< "px": solveNodes reports flow residuals
  std::string method_;
};

/// Learns from dense optical flow (DIS or TV-L1).
class FlowBasisLearner : public BasisLearnerBase
{
public:
  FlowBasisLearner(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera, LearnerConfig config);
  ~FlowBasisLearner() override;
  void addPair(const cv::Mat& prev8, const cv::Mat& cur8, const Vector6d& motion) override;
  /// Adds a measured flow field (CV_32FC2, full resolution) directly.
  void addFlow(const cv::Mat& flow, const cv::Mat& prev8, const Vector6d& motion);

private:
  friend class CombinedBasisLearner;
  void solveNodes(std::vector<Eigen::MatrixXd>& W, std::vector<int>& count, std::vector<double>& rms,
                  double ridge) const override;
  struct State;
  std::unique_ptr<State> s_;
  std::vector<std::vector<cv::Vec2f>> samples_;  ///< per pair, per node: flow minus known flow
  std::vector<std::vector<uchar>> valid_;        ///< per pair, per node
};

/// Learns from the image gradients directly (brightness constancy, no optical flow).
class GradientBasisLearner : public BasisLearnerBase
{
public:
  GradientBasisLearner(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera, LearnerConfig config);
  void addPair(const cv::Mat& prev8, const cv::Mat& cur8, const Vector6d& motion) override;

private:
  friend class CombinedBasisLearner;
  void solveNodes(std::vector<Eigen::MatrixXd>& W, std::vector<int>& count, std::vector<double>& rms,
                  double ridge) const override;
  std::vector<Eigen::MatrixXd> A_;  ///< per node (2L × 2L)
  std::vector<Eigen::VectorXd> b_;  ///< per node (2L)
  std::vector<double> c_;           ///< per node Σ Dt²/J (residual report)
  std::vector<double> m_;           ///< per node: pixels accumulated
  std::vector<int> n_;              ///< per node: pairs that contributed
  std::vector<int> last_pair_;      ///< per node: the last pair that contributed
};

/// Both learners on the same pairs, their per-node maps averaged. Their errors differ in kind
/// (the dense flow is smoothed across depth edges and reduced by a median per cell; the gradient
/// fit linearises brightness constancy). On three learning splits of 7-Scenes frames 0-349 the
/// mean beat the flow learner on rotation in all three and on direction and translation in two
/// (doc/accuracy.md); on the rendered corridor it is worse. The basis uncertainty comes from the flow
/// learner's residual.
class CombinedBasisLearner : public BasisLearnerBase
{
public:
  CombinedBasisLearner(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera, LearnerConfig config);
  void addPair(const cv::Mat& prev8, const cv::Mat& cur8, const Vector6d& motion) override;

private:
  void solveNodes(std::vector<Eigen::MatrixXd>& W, std::vector<int>& count, std::vector<double>& rms,
                  double ridge) const override;
  FlowBasisLearner flow_;
  GradientBasisLearner gradients_;
};

/// The learner of the tools when none is named: dense flow. The combined learner is better on
/// 7-Scenes, worse on the rendered corridor (doc/accuracy.md).
constexpr const char* kDefaultLearner = "flow";

/// The learner named `method`: "flow" (FlowBasisLearner), "gradients" (GradientBasisLearner) or
/// "combined" (CombinedBasisLearner); throws LearnerError for another name.
std::unique_ptr<BasisLearnerBase> makeLearner(const std::string& method, const PinholeCamera& camera,
                                              const Eigen::Isometry3d& T_base_camera, const LearnerConfig& config);

class FrameSource;
/// Feeds frames a..b of `seq` to `learner`: pairs `step` frames apart (a high-frame-rate
/// recording learns better from the larger flows of frames a few intervals apart); a repeated,
/// byte-identical frame is skipped and the pair spans the merged interval; with base_link's
/// motion between the poses at (stamp + time_offset_s), interpolated in the sequence's own
/// poses. Pairs whose shifted stamps fall outside the poses are skipped. `progress(done, total)`
/// is called per pair. Returns the pairs used; throws LearnerError when none could be used.
int learnFromSequence(const FrameSource& seq, int a, int b, double time_offset_s, BasisLearnerBase& learner,
                      const std::function<void(int, int)>& progress = {}, int step = 1);

/// Colour-coded picture of each basis flow (hue = direction, saturation = magnitude, one
/// panel per DOF, a colour wheel as the legend), for the flow of a unit motion scaled to a
/// typical per-frame step (`step_m`, `step_rad`).
cv::Mat basisPicture(const BasisFlowField& basis, double step_m, double step_rad);

}  // namespace hfr_egomotion
