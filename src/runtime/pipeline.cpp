#include "hfr_egomotion/runtime/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace hfr_egomotion
{
namespace
{
bool sameImage(const cv::Mat& a, const cv::Mat& b)
{
  if (a.empty() || a.size() != b.size() || a.type() != b.type())
    return false;
  const size_t row = static_cast<size_t>(a.cols) * a.elemSize();
  for (int r = 0; r < a.rows; ++r)
    if (std::memcmp(a.ptr(r), b.ptr(r), row) != 0)
      return false;
  return true;
}
}  // namespace

std::string PipelineConfig::validate() const
{
  std::ostringstream os;
  if (!(expected_rate >= 0.0) || !std::isfinite(expected_rate))
    os << "expected_rate must be >= 0 (0: from the stamps); ";
  if (!(merge_factor >= 0.0 && merge_factor < 1.0))
    os << "merge_factor must be in [0, 1); ";
  if (!(restart_factor > 1.0) || !std::isfinite(restart_factor))
    os << "restart_factor must be > 1 and finite; ";
  if (!(unestimated_variance > 0.0) || !std::isfinite(unestimated_variance))
    os << "unestimated_variance must be > 0 and finite; ";
  return os.str();
}

const char* frameOutcomeName(FrameOutcome o)
{
  switch (o)
  {
    case FrameOutcome::Estimated:
      return "estimated";
    case FrameOutcome::Started:
      return "started";
    case FrameOutcome::Duplicate:
      return "duplicate";
    case FrameOutcome::Merged:
      return "merged";
    case FrameOutcome::RestartGap:
      return "restart (gap)";
    case FrameOutcome::RestartBackwards:
      return "restart (time went back)";
    case FrameOutcome::NotReady:
      return "no basis";
  }
  return "?";
}

EgomotionPipeline::EgomotionPipeline(EstimatorConfig estimator_config, PipelineConfig config)
  : estimator_config_(std::move(estimator_config)), config_(config)
{
  std::string err = estimator_config_.validate() + config_.validate();
  if (!err.empty())
    throw std::invalid_argument("invalid pipeline parameters: " + err);
}

void EgomotionPipeline::build(const BasisFlowField& basis, const EstimatorConfig& config)
{
  // Both made before either is replaced: a throw leaves the pipeline as it was.
  std::unique_ptr<EgomotionEstimator> e(new EgomotionEstimator(basis, config));
  std::unique_ptr<MotionPrior> p(new MotionPrior(e->basis().dofs(), config, e->defaultPriorInformation()));
  estimator_ = std::move(e);
  prior_ = std::move(p);
}

void EgomotionPipeline::setBasis(BasisFlowField basis)
{
  build(basis, estimator_config_);
  basis_ = std::move(basis);
  have_prev_ = false;
  prev_owner_.reset();
}

void EgomotionPipeline::setEstimatorConfig(EstimatorConfig config)
{
  const std::string err = config.validate();
  if (!err.empty())
    throw std::invalid_argument("invalid estimator parameters: " + err);
  if (estimator_)
    build(basis_, config);
  estimator_config_ = std::move(config);
}

void EgomotionPipeline::replaceBasis(BasisFlowField basis)
{
  if (!estimator_)
    throw std::logic_error("replaceBasis before setBasis");
  estimator_->setBasis(std::move(basis));
}

void EgomotionPipeline::restart()
{
  interval_count_ = interval_next_ = 0;  // a restart starts the nominal period again
  have_prev_ = false;
  prev_owner_.reset();
  if (prior_)
    prior_->reset();
  if (estimator_)
    estimator_->resetDepth();  // the map was in the camera of a frame the next pair does not follow
}

void EgomotionPipeline::reset(bool reset_odometry)
{
  restart();
  have_last_ = false;
  if (reset_odometry)
    setPose(Eigen::Isometry3d::Identity());
  ++counts_.resets;
}

void EgomotionPipeline::setPose(const Eigen::Isometry3d& pose)
{
  pose_ = pose;
  pose_cov_.setZero();
}

double EgomotionPipeline::nominalPeriod() const
{
  if (config_.expected_rate > 0.0)
    return 1.0 / config_.expected_rate;
  if (interval_count_ == 0)
    return 0.0;
  double v[kWindow];
  std::copy(intervals_, intervals_ + interval_count_, v);
  const int mid = interval_count_ / 2;
  std::nth_element(v, v + mid, v + interval_count_);
  if (interval_count_ % 2 == 1)
    return v[mid];
  return 0.5 * (v[mid] + *std::max_element(v, v + mid));
}

void EgomotionPipeline::noteInterval(double dt)
{
  intervals_[interval_next_] = dt;
  interval_next_ = (interval_next_ + 1) % kWindow;
  interval_count_ = std::min(interval_count_ + 1, kWindow);
}

void EgomotionPipeline::keep(double stamp, FramePyramid& frame, std::shared_ptr<const void> owner)
{
  std::swap(prev_, frame);
  prev_owner_ = std::move(owner);
  prev_stamp_ = stamp;
  have_prev_ = true;
}

PipelineResult EgomotionPipeline::process(double stamp, FramePyramid& frame, std::shared_ptr<const void> owner)
{
  PipelineResult r;
  if (!estimator_)
    return r;
  // The nominal period from the intervals before this frame. An interval joins them when the
  // frame is estimated or a duplicate (a camera period); a gap or a jump back empties them, so
  // that a camera whose rate changes is followed from its next interval on.
  const double nominal = nominalPeriod();
  const bool went_back = have_last_ && stamp < last_stamp_;
  const double since_last = have_last_ ? stamp - last_stamp_ : 0.0;
  last_stamp_ = stamp;
  have_last_ = true;
  if (went_back)
  {
    restart();
    setPose(Eigen::Isometry3d::Identity());
    ++counts_.restarts_backwards;
    keep(stamp, frame, std::move(owner));
    r.outcome = FrameOutcome::RestartBackwards;
    return r;
  }
  if (!have_prev_ || !frame.compatible(prev_))
  {
    restart();
    ++counts_.started;
    keep(stamp, frame, std::move(owner));
    r.outcome = FrameOutcome::Started;
    return r;
  }
  const double dt = stamp - prev_stamp_;
  // Relative slack of 1e-9: stamps are nanoseconds, and an interval of exactly restart_factor
  // periods (frames lost upstream) is still estimated.
  if (nominal > 0.0 && dt > config_.restart_factor * nominal * (1.0 + 1e-9))
  {
    restart();
    ++counts_.restarts_gap;
    keep(stamp, frame, std::move(owner));
    r.outcome = FrameOutcome::RestartGap;
    r.dt = dt;
    return r;
  }
  if (!(dt > 0.0) || (nominal > 0.0 && dt < config_.merge_factor * nominal))
  {
    ++counts_.merged;
    r.outcome = FrameOutcome::Merged;
    r.dt = dt;
    return r;
  }
  if (since_last > 0.0)
    noteInterval(since_last);
  // A repeated frame (cameras and bags repeat frames) carries no motion: skipped, so the next
  // frame is estimated over the merged interval instead of a zero-velocity spike.
  const int finest = estimator_config_.finestLevel();
  if (sameImage(frame.level(finest).blurred, prev_.level(finest).blurred))
  {
    ++counts_.duplicates;
    r.outcome = FrameOutcome::Duplicate;
    return r;
  }

  const auto t0 = std::chrono::steady_clock::now();
  VectorK prior_mean;
  MatrixK prior_info;
  const bool has_prior = prior_->predict(dt, prior_mean, prior_info);
  r.estimate = has_prior ? estimator_->estimate(prev_, frame, &prior_mean, &prior_info)
                         : estimator_->estimate(prev_, frame);
  prior_->update(r.estimate, dt);
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.outcome = FrameOutcome::Estimated;
  r.dt = dt;
  ++counts_.estimated;
  counts_.flagged += r.estimate.valid ? 0 : 1;

  // K DOF into the 6-DOF twist; the DOF not estimated are zero with a large variance.
  const std::vector<Dof>& dofs = estimator_->basis().dofs();
  const Vector6d y6 = embedDofs(r.estimate.y, dofs);
  Matrix6d cov6 = Matrix6d::Zero();  // per-frame motion
  for (size_t i = 0; i < dofs.size(); ++i)
    for (size_t j = 0; j < dofs.size(); ++j)
      cov6(static_cast<int>(dofs[i]), static_cast<int>(dofs[j])) =
          r.estimate.covariance(static_cast<int>(i), static_cast<int>(j));
  r.velocity = y6 / dt;
  r.velocity_covariance = cov6 / (dt * dt);
  for (int a = 0; a < 6; ++a)
    if (std::find(dofs.begin(), dofs.end(), static_cast<Dof>(a)) == dofs.end())
      r.velocity_covariance(a, a) = config_.unestimated_variance;
  // The camera's motion: T_bc⁻¹ exp(y) T_bc = exp(Ad(T_bc⁻¹) y), so its twist's covariance is
  // Ad(T_bc⁻¹) Σ Ad(T_bc⁻¹)ᵀ.
  const Eigen::Isometry3d& T_bc = estimator_->basis().baseToCamera();
  r.camera_motion = cameraMotion(r.estimate.y, dofs, T_bc);
  const Matrix6d ad_cb = adjoint(T_bc.inverse());
  r.camera_covariance = ad_cb * cov6 * ad_cb.transpose();
  // Pose: T_k = T_{k−1} exp(y); its covariance (odom-frame perturbation) grows by Ad Σ Adᵀ.
  const Matrix6d ad = adjoint(pose_);
  pose_ = pose_ * expSE3(y6);
  pose_cov_ += ad * cov6 * ad.transpose();
  keep(stamp, frame, std::move(owner));
  return r;
}
}  // namespace hfr_egomotion
