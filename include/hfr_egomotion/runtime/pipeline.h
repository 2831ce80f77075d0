/// @file pipeline.h
/// @brief The per-frame policy of every front end (the ROS nodelet, run_sequence, evaluate):
/// the estimator, the motion prior, the previous frame, duplicate frames, the time rules, one
/// reset, the 6-DOF twist with the variance of the DOF not estimated, and the integrated pose.
///
/// Time rules (doc/design.md, "Time"): the nominal frame period is 1 / expected_rate when
/// set, else the median of the last 30 intervals between frames received that were estimated
/// or skipped as duplicates (a restart empties them; while there are none, nothing is merged or
/// restarts). An interval
/// under merge_factor × nominal is merged with the next (the frame is skipped, the next one is
/// estimated against the same previous frame); one over restart_factor × nominal restarts the
/// estimator (no velocity is produced from it; the pose is kept); a stamp that goes back (a bag
/// loop, a /clock reset) restarts and resets the odometry to the identity; a stamp equal to the
/// previous one is merged. After a restart the frame is kept as the new start; so is a frame of
/// another image size. A byte-identical frame (a camera or bag repeat)
/// is skipped as a duplicate. Each case is counted under its own name.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/geometry.h"
#include "hfr_egomotion/runtime/gradients.h"

namespace hfr_egomotion
{
/// Parameters of the time rules and of the published twist.
struct PipelineConfig
{
  double expected_rate = 0.0;    ///< Hz; 0: the nominal period is the median of the last 30 intervals
  double merge_factor = 0.2;     ///< intervals under this × nominal are merged with the next
  double restart_factor = 5.0;   ///< intervals over this × nominal restart the estimator
  double unestimated_variance = 1e6;  ///< variance published for the DOF not estimated, (m/s)² or (rad/s)²
  /// Empty string when valid, else what is wrong (naming the parameter).
  std::string validate() const;
};

/// What became of a frame.
enum class FrameOutcome
{
  Estimated,   ///< a motion estimate against the previous frame
  Started,     ///< the first frame (or the first after reset()): kept as the start
  Duplicate,   ///< identical to the previous frame: skipped
  Merged,      ///< interval under merge_factor × nominal: skipped, merged with the next
  RestartGap,  ///< interval over restart_factor × nominal: restarted, kept as the new start
  RestartBackwards,  ///< the stamp went back: restarted, odometry reset, new start
  NotReady     ///< no basis yet (setBasis not called)
};
const char* frameOutcomeName(FrameOutcome o);

/// The result of one frame: the estimate, and for FrameOutcome::Estimated the published
/// quantities.
struct PipelineResult
{
  FrameOutcome outcome = FrameOutcome::NotReady;
  MotionEstimate estimate;      ///< K DOF, per-frame motion (Estimated only)
  double dt = 0.0;              ///< seconds between the two frames used
  Vector6d velocity = Vector6d::Zero();            ///< base_link twist (v, ω), 0 where not estimated
  Matrix6d velocity_covariance = Matrix6d::Zero(); ///< unestimated_variance on the DOF not estimated
  /// The camera's motion over the interval, T_prev_cur in the optical frame (cameraMotion), and
  /// the covariance of its per-frame twist log(T_prev_cur): the base_link motion's covariance
  /// through the mounting's adjoint (the DOF not estimated are held at zero and add nothing).
  Eigen::Isometry3d camera_motion = Eigen::Isometry3d::Identity();
  Matrix6d camera_covariance = Matrix6d::Zero();
  double ms = 0.0;              ///< time of the estimate (prior and solve)
};

/// Counts of every outcome since construction (or the last clearCounts).
struct PipelineCounts
{
  uint64_t estimated = 0, flagged = 0, started = 0, duplicates = 0, merged = 0, restarts_gap = 0,
           restarts_backwards = 0, resets = 0;
};

/// One camera's per-frame pipeline. Not thread-safe: one instance per camera and thread.
/// Frames are pyramids as the estimator reads them (FramePyramid: built, or views of a
/// message's buffers); the pipeline keeps the previous frame by swapping it with the caller's
/// pyramid, so a caller that builds into the same object every frame allocates nothing.
class EgomotionPipeline
{
public:
  /// Throws std::invalid_argument on an invalid configuration.
  EgomotionPipeline(EstimatorConfig estimator_config, PipelineConfig config);

  /// A new basis (a new camera): a new estimator and motion prior, and a restart (the odometry
  /// is kept).
  void setBasis(BasisFlowField basis);
  /// Replaces the basis of the current estimator (same image size, grid and DOF) keeping the
  /// previous frame and the motion prior: for a basis that changes from frame to frame.
  void replaceBasis(BasisFlowField basis);
  /// New estimator parameters while running (those of the table marked runtime_safe: noises,
  /// priors, the loss): a new estimator from the basis given to setBasis and a new motion
  /// prior; the previous frame and the odometry are kept, the depth feedback starts again.
  /// Throws std::invalid_argument on an invalid configuration, leaving everything as it was.
  void setEstimatorConfig(EstimatorConfig config);
  bool ready() const { return estimator_ != nullptr; }
  /// The estimator, or null before setBasis.
  const EgomotionEstimator* estimator() const { return estimator_.get(); }
  const EstimatorConfig& estimatorConfig() const { return estimator_config_; }
  const PipelineConfig& config() const { return config_; }

  /// One frame stamped `stamp` seconds. `frame` must have the schedule's levels with
  /// gradients (EgomotionEstimator::levelWithoutGradients). When the frame is kept as the
  /// previous one, `frame` is swapped with the pyramid held so far and `owner` (the memory
  /// behind a view, or null) is held until the next kept frame.
  PipelineResult process(double stamp, FramePyramid& frame, std::shared_ptr<const void> owner = nullptr);

  /// Restarts the estimation: the previous frame, the motion prior and the depth feedback are
  /// dropped; the next frame is a new start. `reset_odometry` also sets the pose to the
  /// identity with zero covariance. Counted as a reset.
  void reset(bool reset_odometry = true);
  /// Sets the integrated pose and clears its covariance (a known start, e.g. ground truth).
  void setPose(const Eigen::Isometry3d& pose);

  /// The pose of base_link integrated from the estimates (T_k = T_{k−1} exp(y)), and its
  /// covariance as a perturbation in the odometry frame (grows by Ad Σ Adᵀ per frame).
  const Eigen::Isometry3d& pose() const { return pose_; }
  const Matrix6d& poseCovariance() const { return pose_cov_; }
  /// The nominal frame period in seconds (0 while unknown).
  double nominalPeriod() const;
  const PipelineCounts& counts() const { return counts_; }
  bool hasPrevious() const { return have_prev_; }

private:
  /// A new estimator and motion prior for `basis` and `config`.
  void build(const BasisFlowField& basis, const EstimatorConfig& config);
  void restart();
  void keep(double stamp, FramePyramid& frame, std::shared_ptr<const void> owner);
  void noteInterval(double dt);

  EstimatorConfig estimator_config_;
  PipelineConfig config_;
  BasisFlowField basis_;  ///< as given to setBasis
  std::unique_ptr<EgomotionEstimator> estimator_;
  std::unique_ptr<MotionPrior> prior_;
  FramePyramid prev_;
  std::shared_ptr<const void> prev_owner_;
  bool have_prev_ = false;
  double prev_stamp_ = 0.0;     ///< stamp of the previous kept frame
  double last_stamp_ = 0.0;     ///< stamp of the last frame received
  bool have_last_ = false;
  static constexpr int kWindow = 30;
  double intervals_[kWindow] = {};
  int interval_count_ = 0, interval_next_ = 0;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
  Matrix6d pose_cov_ = Matrix6d::Zero();
  PipelineCounts counts_;
};
}  // namespace hfr_egomotion
