#include "egomotion_ros.h"
#include "parameters.h"

#include "hfr_egomotion/CameraMotion.h"

#include "hfr_egomotion/runtime/depth_filter.h"

#include <chrono>
#include <cmath>

#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <geometry_msgs/TwistWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <std_msgs/String.h>

namespace hfr_egomotion
{
namespace
{
bool sameIntrinsics(double a, double b)
{
  return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(a));
}
}  // namespace

EgomotionRos::EgomotionRos(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh), diag_(nh, pnh, diagnosticsName(pnh, "egomotion"))
{
  std::string schedule;
  EstimatorConfig config;  // the pipeline keeps it once built
  base_frame_ = "base_link";
  odom_frame_ = "odom";
  // Each parameter by the table (doc/ros_api.md): a wrong type or a value out of range is
  // refused by name, never replaced by the default.
  const std::vector<ParameterSpec>& T = egomotionNodeletParameters();
  warnUnknownParameters(pnh_, T, "egomotion");
  readChecked(pnh_, T, "basis_file", basis_file_);
  readChecked(pnh_, T, "dofs", analytic_.dofs);
  readChecked(pnh_, T, "translation_model", analytic_.translation_model);
  readChecked(pnh_, T, "assumed_depth", analytic_.assumed_depth);
  readChecked(pnh_, T, "max_range", analytic_.max_range);
  readChecked(pnh_, T, "far_depth", analytic_.far_depth);
  readChecked(pnh_, T, "depth_spread", analytic_.depth_spread);
  readChecked(pnh_, T, "ground_spread", analytic_.ground_spread);
  readChecked(pnh_, T, "grid_cols", analytic_.grid_cols);
  readChecked(pnh_, T, "grid_rows", analytic_.grid_rows);
  readChecked(pnh_, T, "base_frame", base_frame_);
  readChecked(pnh_, T, "odom_frame", odom_frame_);
  readChecked(pnh_, T, "publish_tf", publish_tf_);
  readChecked(pnh_, T, "path_max_poses", path_max_poses_);
  readChecked(pnh_, T, "unestimated_variance", pipeline_config_.unestimated_variance);
  readChecked(pnh_, T, "expected_rate", pipeline_config_.expected_rate);
  readChecked(pnh_, T, "merge_factor", pipeline_config_.merge_factor);
  readChecked(pnh_, T, "restart_factor", pipeline_config_.restart_factor);
  readChecked(pnh_, T, "debug_pointers", debug_pointers_);
  readChecked(pnh_, T, "expected_min_rate", min_freq_);
  readChecked(pnh_, T, "expected_max_rate", max_freq_);
  readChecked(pnh_, T, "max_speed", motion_bounds_.max_speed);
  readChecked(pnh_, T, "max_yaw_rate", motion_bounds_.max_yaw_rate);
  readChecked(pnh_, T, "min_depth", motion_bounds_.min_depth);
  readChecked(pnh_, T, "schedule_from_bounds", motion_bounds_.schedule_from_bounds);
  for (const ConfigField& f : estimatorConfigFields())  // the same names as config/estimator_*.yaml
  {
    if (f.real)
      readChecked(pnh_, T, f.name, config.*(f.real));
    else if (f.integer)
      readChecked(pnh_, T, f.name, config.*(f.integer));
    else
      readChecked(pnh_, T, f.name, config.*(f.flag));
  }
  schedule = formatSchedule(config.schedule);
  readChecked(pnh_, T, "schedule", schedule);
  std::string loss = robustLossName(config.loss), accumulation = config.moment_accumulation ? "moments" : "direct";
  readChecked(pnh_, T, "loss", loss);
  readChecked(pnh_, T, "accumulation", accumulation);
  config.moment_accumulation = accumulation == "moments";
  config.loss = parseRobustLoss(loss);
  checkAnalyticBasisConfig(analytic_);  // a bad DOF list is refused here, by name
  config.schedule = parseSchedule(schedule);
  base_schedule_ = config.schedule;
  if (!(max_freq_ >= min_freq_))
    throw std::invalid_argument("~expected_max_rate must be at least ~expected_min_rate");
  // Validates what no single entry of the table can (the schedule's order, ...).
  pipeline_.reset(new EgomotionPipeline(config, pipeline_config_));
  std::vector<double> mount;
  if (pnh_.getParam("camera_mount", mount))
  {
    if (mount.size() != 4)
      throw std::invalid_argument("~camera_mount must be [forward, left, up, pitch_down_deg]");
    mount_ = cameraMount(mount[0], mount[1], mount[2], mount[3] * M_PI / 180.0);
    have_mount_ = true;
  }
  else
  {
    tf_buffer_.reset(new tf2_ros::Buffer);
    tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh_));
  }

  diag_.setHardwareID("none");
  rates_.reset(new RateDiagnostics(min_freq_, max_freq_, diag_));
  diag_.add("estimator", this, &EgomotionRos::diagnose);

  twist_pub_ = nh_.advertise<geometry_msgs::TwistStamped>("egomotion/twist", 10);
  twist_cov_pub_ = nh_.advertise<geometry_msgs::TwistWithCovarianceStamped>("egomotion/twist_with_covariance", 10);
  odom_pub_ = nh_.advertise<nav_msgs::Odometry>("egomotion/odom", 10);
  path_pub_ = nh_.advertise<nav_msgs::Path>("egomotion/path", 1);
  // For the stages that follow (translational flow, depth): the motion in the camera's frame.
  camera_motion_pub_ = nh_.advertise<CameraMotion>("egomotion/camera_motion", 10);
  if (debug_pointers_)
    debug_pub_ = nh_.advertise<std_msgs::String>("debug/egomotion_pointers", 100);
  reset_srv_ = pnh_.advertiseService("reset", &EgomotionRos::onReset, this);
  // dynamic_reconfigure for the parameters safe to change while running, starting from the
  // values read and checked above.
  dynamic_reconfigure::Config start;
  EgomotionConfig::__getDefault__().__toMessage__(start);
  for (auto& d : start.doubles)
    for (const ConfigField& f : estimatorConfigFields())
      if (d.name == f.name && f.real)
        d.value = config.*(f.real);
  for (auto& str : start.strs)
    if (str.name == "loss")
      str.value = robustLossName(config.loss);
  EgomotionConfig initial = EgomotionConfig::__getDefault__();
  initial.__fromMessage__(start);
  reconfigure_.reset(new ReconfigureServer<EgomotionConfig>(
      pnh_, initial, T, [this](const EgomotionConfig& c) { return onReconfigure(c); }));
  sub_ = nh_.subscribe("gradients", 20, &EgomotionRos::onGradients, this);
  // Diagnostics also go out when no frames arrive (a stalled camera is worth reporting).
  diag_timer_ = diagnosticsTimer(nh_, diag_);
}

bool EgomotionRos::onReset(std_srvs::Empty::Request&, std_srvs::Empty::Response&)
{
  pipeline_->reset();  // previous frame, motion prior, depth feedback and odometry
  path_.clear();
  latencies_ms_.clear();
  ROS_INFO("hfr_egomotion egomotion: reset: the estimator restarts, the integration at the identity");
  return true;
}

bool EgomotionRos::baseToCamera(const SpatioTemporalGradients& msg, Eigen::Isometry3d& T)
{
  if (have_mount_)
  {
    T = mount_;
    return true;
  }
  try
  {
    const geometry_msgs::TransformStamped t =
        tf_buffer_->lookupTransform(base_frame_, msg.header.frame_id, msg.header.stamp);
    const auto& r = t.transform.rotation;
    T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(t.transform.translation.x, t.transform.translation.y, t.transform.translation.z);
    // The mounting is looked up once per estimator: the listener would otherwise wake for every
    // /tf message (this nodelet's own odom -> base_link at camera rate, and the robot's). Static
    // transforms stay in the buffer; a later lookup that fails listens again.
    tf_listener_.reset();
    return true;
  }
  catch (const tf2::TransformException& e)
  {
    if (!tf_listener_)
      tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh_));
    mount_error_ = e.what();  // the caller keeps the frame or drops it
    return false;
  }
}

bool EgomotionRos::ensureEstimator(const SpatioTemporalGradients& msg)
{
  const int d = static_cast<int>(msg.downsample);
  if (const EgomotionEstimator* estimator = pipeline_->estimator())
  {
    const PinholeCamera& c = estimator->basis().camera();
    if (c.width == static_cast<int>(msg.levels[0].width) && c.height == static_cast<int>(msg.levels[0].height) &&
        sameIntrinsics(c.fx, msg.levels[0].fx) && sameIntrinsics(c.cx, msg.levels[0].cx))
      return true;
    ROS_WARN("hfr_egomotion egomotion: the camera changed; rebuilding the basis");
  }
  // A basis file refused for this camera stays refused: do not read it again every frame.
  const std::string camera_key = std::to_string(msg.source_width) + "x" + std::to_string(msg.source_height) + " " +
                                 std::to_string(msg.source_intrinsics[0]) + " " + std::to_string(msg.source_intrinsics[1]) +
                                 " " + std::to_string(msg.source_intrinsics[2]) + " " +
                                 std::to_string(msg.source_intrinsics[3]) + " /" + std::to_string(d);
  if (!basis_error_.empty() && refused_for_ == camera_key)
  {
    drops_.drop("no basis", basis_error_);
    return false;
  }
  PinholeCamera cam;
  cam.width = static_cast<int>(msg.source_width);
  cam.height = static_cast<int>(msg.source_height);
  cam.fx = msg.source_intrinsics[0];
  cam.fy = msg.source_intrinsics[1];
  cam.cx = msg.source_intrinsics[2];
  cam.cy = msg.source_intrinsics[3];
  try
  {
    BasisFlowField basis;
    if (!basis_file_.empty())
    {
      basis = BasisFlowField::load(basis_file_);
      const PinholeCamera& b = basis.camera();
      if (b.width != cam.width || b.height != cam.height)
        throw std::invalid_argument("basis file '" + basis_file_ + "' is for " + std::to_string(b.width) + "x" +
                                    std::to_string(b.height) + " images, camera_info says " +
                                    std::to_string(cam.width) + "x" + std::to_string(cam.height));
      if (!sameIntrinsics(b.fx, cam.fx) || !sameIntrinsics(b.fy, cam.fy) || !sameIntrinsics(b.cx, cam.cx) ||
          !sameIntrinsics(b.cy, cam.cy))
        throw std::invalid_argument("basis file '" + basis_file_ + "' has intrinsics fx " + std::to_string(b.fx) +
                                    " fy " + std::to_string(b.fy) + " cx " + std::to_string(b.cx) + " cy " +
                                    std::to_string(b.cy) + ", camera_info has " + std::to_string(cam.fx) + " " +
                                    std::to_string(cam.fy) + " " + std::to_string(cam.cx) + " " + std::to_string(cam.cy));
    }
    else
    {
      Eigen::Isometry3d T_bc;
      if (!baseToCamera(msg, T_bc))
        return false;
      basis = makeAnalyticBasis(cam, T_bc, analytic_, "ROS parameters");
    }
    pipeline_->setBasis(basis.resampled(d));
    if (motion_bounds_.schedule_from_bounds)
      planSchedule(static_cast<int>(msg.levels.size()));
    const BasisFlowField& ready = pipeline_->estimator()->basis();
    basis_error_.clear();
    ROS_INFO_STREAM("hfr_egomotion egomotion: basis ready: " << ready.provenance << ", " << ready.numDofs() << " DOF");
    if (ready.covariance_model.source == "default")
      ROS_WARN("hfr_egomotion egomotion: the covariance model is the uncalibrated default: the published "
               "covariances are not consistent on a real camera (README, \"The published covariance\"); "
               "calibrate it with run_sequence RECORDING --basis FILE --calibrate-into FILE2");
    return true;
  }
  catch (const std::exception& e)
  {
    basis_error_ = e.what();
    refused_for_ = basis_file_.empty() ? "" : camera_key;  // analytic bases may succeed later
    drops_.drop("no basis", e.what());
    return false;
  }
}

void EgomotionRos::planSchedule(int levels)
{
  // The per-frame motion is largest at the lowest rate the chain is expected to run at.
  const double fps = pipeline_config_.expected_rate > 0.0 ? pipeline_config_.expected_rate : min_freq_;
  const PinholeCamera& cam = pipeline_->estimator()->basis().camera();  // the messages' level 0
  const std::vector<LevelIterations> wanted = motionBoundSchedule(base_schedule_, motion_bounds_, cam, fps);
  const std::vector<LevelIterations> planned = motionBoundSchedule(base_schedule_, motion_bounds_, cam, fps, levels - 1);
  if (planned.front().level < wanted.front().level)
    ROS_WARN("hfr_egomotion egomotion: the motion bounds (max_speed %g m/s at min_depth %g m, max_yaw_rate %g "
             "rad/s, %g Hz) want the schedule to start at level %d, the gradient messages have %d levels: set "
             "gradients/pyramid_levels to %d",
             motion_bounds_.max_speed, motion_bounds_.min_depth, motion_bounds_.max_yaw_rate, fps,
             wanted.front().level, levels, wanted.front().level + 1);
  EstimatorConfig next = pipeline_->estimatorConfig();
  if (formatSchedule(next.schedule) == formatSchedule(planned))
    return;
  next.schedule = planned;
  pipeline_->setEstimatorConfig(next);
  ROS_INFO("hfr_egomotion egomotion: schedule %s (from %s: the motion bounds at %dx%d and %g Hz)",
           formatSchedule(planned).c_str(), formatSchedule(base_schedule_).c_str(), cam.width, cam.height, fps);
}

void EgomotionRos::onGradients(const SpatioTemporalGradients::ConstPtr& msg)
{
  rates_->in.tick();
  if (debug_pointers_)
  {
    std_msgs::String s;
    s.data = std::to_string(msg->header.stamp.toNSec()) + " " + std::to_string(reinterpret_cast<uintptr_t>(msg.get()));
    debug_pub_.publish(s);
  }
  processGradients(msg);
  diag_.update();
}

void EgomotionRos::processGradients(const SpatioTemporalGradients::ConstPtr& msg)
{
  try
  {
    const int needed = pipeline_->estimatorConfig().pyramidLevels();
    if (msg->levels.empty() || msg->downsample < 1 || static_cast<int>(msg->levels.size()) < needed)
    {
      drops_.drop("invalid input", "gradient message has " + std::to_string(msg->levels.size()) +
                                " levels, the schedule needs " + std::to_string(needed));
      return;
    }
    for (const auto& L : msg->levels)
    {
      const size_t n = static_cast<size_t>(L.width) * L.height;
      // n values each; none on a level the gradient nodelet does not compute (below its
      // first_gradient_level); or, from earlier versions, the blurred image without gradients.
      const bool grads = L.gx.size() == n && L.gy.size() == n, no_grads = L.gx.empty() && L.gy.empty();
      if (!(L.blurred.empty() && no_grads) && !(L.blurred.size() == n && (grads || no_grads)))
      {
        drops_.drop("invalid input", "gradient level buffers do not match their size");
        return;
      }
    }
    mount_error_.clear();
    if (!ensureEstimator(*msg))
    {
      if (!mount_error_.empty())
      {
        // The transform may come a moment later (a bag plays tf_static with the first image):
        // the latest such frame waits to be the start; only the one it replaces is dropped.
        if (waiting_for_mount_)
          drops_.drop("no base-to-camera transform", mount_error_);
        else
          drops_.warn("waiting for the base-to-camera transform: " + mount_error_);
        waiting_for_mount_ = msg;
      }
      return;
    }
    if (waiting_for_mount_)
    {
      const SpatioTemporalGradients::ConstPtr first = waiting_for_mount_;
      waiting_for_mount_.reset();
      if (first->header.stamp < msg->header.stamp)
        processGradients(first);  // the estimator is ready now: it starts on the kept frame
      else
        drops_.drop("no base-to-camera transform", "a frame kept while waiting for the transform came after this one");
    }
    // Read-only views of the shared message; the estimator never writes to them.
    view_.setViews(static_cast<int>(msg->levels.size()), [&msg](int l, PyramidLevel& out) {
      const GradientLevel& L = msg->levels[static_cast<size_t>(l)];
      const int h = static_cast<int>(L.height), w = static_cast<int>(L.width);
      const bool have = !L.blurred.empty(), grads = have && L.gx.size() == L.blurred.size();
      out.blurred = have ? cv::Mat(h, w, CV_32F, const_cast<float*>(L.blurred.data())) : cv::Mat();
      out.gx = grads ? cv::Mat(h, w, CV_32F, const_cast<float*>(L.gx.data())) : cv::Mat();
      out.gy = grads ? cv::Mat(h, w, CV_32F, const_cast<float*>(L.gy.data())) : cv::Mat();
    });
    // The gradient nodelet may skip the gradients of fine levels (~first_gradient_level).
    const int missing = pipeline_->estimator()->levelWithoutGradients(view_);
    if (missing >= 0)
    {
      drops_.drop("invalid input", "the gradient messages have no gradients at pyramid level " +
                                       std::to_string(missing) + ", which the estimator's schedule uses: set "
                                       "gradients/first_gradient_level to at most " + std::to_string(missing));
      return;
    }
    // Stamps in seconds from the first message's: a double keeps nanoseconds over days, where
    // seconds since 1970 would round intervals to a fraction of a microsecond.
    if (!have_origin_)
      stamp_origin_ = msg->header.stamp;
    have_origin_ = true;
    const double stamp = (msg->header.stamp - stamp_origin_).toSec();
    // The pipeline keeps the message alive while it is the previous frame (zero-copy).
    const PipelineResult r =
        pipeline_->process(stamp, view_, std::shared_ptr<const void>(msg.get(), [msg](const void*) {}));
    switch (r.outcome)
    {
      case FrameOutcome::Estimated:
        last_ms_ = r.ms;
        publish(*msg, r);
        break;
      case FrameOutcome::Duplicate:
        drops_.drop("duplicate frame", "frame identical to the previous one; skipped");
        break;
      case FrameOutcome::Merged:
        drops_.drop("merged interval", "frame " + std::to_string(r.dt) + " s after the previous one, under "
                                       "~merge_factor of the nominal period; merged with the next");
        break;
      case FrameOutcome::RestartGap:
        drops_.warn("a gap of more than ~restart_factor frame periods: the estimator restarts on this frame");
        break;
      case FrameOutcome::RestartBackwards:
        path_.clear();
        drops_.warn("time went back (a bag loop or a /clock reset): the estimator and the odometry restart");
        break;
      case FrameOutcome::Started:
      case FrameOutcome::NotReady:
        break;
    }
  }
  catch (const std::exception& e)
  {
    drops_.drop("internal error", e.what());
  }
}

void EgomotionRos::publish(const SpatioTemporalGradients& msg, const PipelineResult& r)
{
  const Vector6d& v = r.velocity;
  const Matrix6d& vel_cov = r.velocity_covariance;
  const Eigen::Isometry3d& pose = pipeline_->pose();
  const Matrix6d& pose_cov = pipeline_->poseCovariance();

  geometry_msgs::TwistStamped::Ptr twist(new geometry_msgs::TwistStamped);
  twist->header.stamp = msg.header.stamp;
  twist->header.frame_id = base_frame_;
  twist->twist.linear.x = v[0];
  twist->twist.linear.y = v[1];
  twist->twist.linear.z = v[2];
  twist->twist.angular.x = v[3];
  twist->twist.angular.y = v[4];
  twist->twist.angular.z = v[5];
  geometry_msgs::TwistWithCovarianceStamped::Ptr twc(new geometry_msgs::TwistWithCovarianceStamped);
  twc->header = twist->header;
  twc->twist.twist = twist->twist;
  nav_msgs::Odometry::Ptr odom(new nav_msgs::Odometry);
  odom->header.stamp = msg.header.stamp;
  odom->header.frame_id = odom_frame_;
  odom->child_frame_id = base_frame_;
  odom->pose.pose = toPose(pose);
  odom->twist.twist = twist->twist;
  CameraMotion::Ptr cm(new CameraMotion);
  for (int i = 0; i < 6; ++i)
  {
    for (int j = 0; j < 6; ++j)
    {
      const size_t k = static_cast<size_t>(6 * i + j);
      twc->twist.covariance[k] = vel_cov(i, j);
      odom->twist.covariance[k] = vel_cov(i, j);
      // A small floor keeps the pose covariance positive definite at the start.
      odom->pose.covariance[k] = pose_cov(i, j) + (i == j ? 1e-9 : 0.0);
      cm->covariance[k] = r.camera_covariance(i, j);
    }
  }
  cm->header = msg.header;  // the current frame's stamp and optical frame
  cm->dt = r.dt;
  cm->motion = toTransform(r.camera_motion);
  for (Dof d : pipeline_->estimator()->basis().dofs())
    cm->dofs.push_back(dofName(d));
  cm->valid = r.estimate.valid;
  twist_pub_.publish(twist);
  twist_cov_pub_.publish(twc);
  odom_pub_.publish(odom);
  camera_motion_pub_.publish(cm);
  latencies_ms_.add((static_cast<double>(steadyNs()) - static_cast<double>(msg.receipt_steady_ns)) * 1e-6);
  rates_->out.tick();

  if (publish_tf_)
  {
    geometry_msgs::TransformStamped t;
    t.header = odom->header;
    t.child_frame_id = base_frame_;
    t.transform = toTransform(pose);
    tf_pub_.sendTransform(t);
  }
  if (path_max_poses_ > 0)
  {
    geometry_msgs::PoseStamped p;
    p.header = odom->header;
    p.pose = odom->pose.pose;
    path_.push_back(p);
    while (static_cast<int>(path_.size()) > path_max_poses_)
      path_.pop_front();
    if (path_pub_.getNumSubscribers() > 0)  // lazy: the path is for rviz
    {
      nav_msgs::Path::Ptr path(new nav_msgs::Path);
      path->header = odom->header;
      path->poses.assign(path_.begin(), path_.end());
      path_pub_.publish(path);
    }
  }
}

std::string EgomotionRos::onReconfigure(const EgomotionConfig& c)
{
  dynamic_reconfigure::Config m;
  c.__toMessage__(m);
  EstimatorConfig next = pipeline_->estimatorConfig();
  for (const auto& d : m.doubles)
    for (const ConfigField& f : estimatorConfigFields())
      if (d.name == f.name && f.real)
        next.*(f.real) = d.value;
  try
  {
    for (const auto& str : m.strs)
      if (str.name == "loss")
        next.loss = parseRobustLoss(str.value);
    pipeline_->setEstimatorConfig(next);  // keeps the previous frame and the odometry
  }
  catch (const std::exception& e)
  {
    return e.what();
  }
  ROS_INFO("hfr_egomotion egomotion: reconfigured; the estimator goes on with the new parameters");
  return "";
}

void EgomotionRos::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  drops_.report(stat);
  if (!basis_error_.empty())
    stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "no basis: " + basis_error_);
  const PipelineCounts& n = pipeline_->counts();
  stat.add("estimates", n.estimated);
  stat.add("flagged (texture-less or ill-conditioned)", n.flagged);
  stat.add("duplicate frames (skipped)", n.duplicates);
  stat.add("merged intervals (under merge_factor)", n.merged);
  stat.add("restarts: gap over restart_factor", n.restarts_gap);
  stat.add("restarts: time went back", n.restarts_backwards);
  stat.add("resets (~reset)", n.resets);
  stat.add("nominal frame period (s)", pipeline_->nominalPeriod());
  stat.add("schedule", formatSchedule(pipeline_->estimatorConfig().schedule));
  stat.add("processing time (ms)", last_ms_);
  if (reconfigure_)
    stat.add("reconfigure requests refused", reconfigure_->refused());
  if (const EgomotionEstimator* e = pipeline_->estimator())
  {
    stat.add("covariance model", e->basis().covariance_model.source);
    if (e->depthFilter())
    {
      stat.add("depth feedback: share of grid nodes measured", e->depthFilter()->measuredFraction());
      stat.add("depth feedback: nodes started again (last frame)", e->depthFilter()->restartedNodes());
      stat.add("depth feedback: ground scale (last frame)", e->depthFilter()->groundScale());
      stat.add("depth feedback: body pitch over the road (deg)", e->depthFilter()->groundPitch() * 180.0 / M_PI);
    }
  }
  if (!latencies_ms_.empty())
  {
    stat.add("latency from image arrival, median of last 4096 (ms)", latencies_ms_.median());
    stat.add("latency from image arrival, 99th percentile of last 4096 (ms)", latencies_ms_.quantile(0.99));
    stat.add("latency from image arrival, last (ms)", latencies_ms_.last());
  }
}
}  // namespace hfr_egomotion
