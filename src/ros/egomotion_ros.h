// ROS glue of the egomotion stage: SpatioTemporalGradients in; twist, odometry, tf and path
// out. Frames follow REP 105: the pose of base_frame in odom_frame, the twist in base_frame.
//
// Threading: callbacks (gradients, ~reset, the diagnostics timer) arrive on one
// single-threaded queue (the nodelet's getNodeHandle()), so state needs no lock.
#pragma once

#include <deque>
#include <map>
#include <memory>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/ros.h>
#include <std_srvs/Empty.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include "hfr_egomotion/EgomotionConfig.h"
#include "hfr_egomotion/SpatioTemporalGradients.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/geometry.h"
#include "hfr_egomotion/runtime/analytic_basis.h"
#include "hfr_egomotion/runtime/pipeline.h"
#include "reconfigure.h"
#include "ros_common.h"

namespace hfr_egomotion
{
class EgomotionRos
{
public:
  /// Reads and validates parameters from `pnh`; throws std::invalid_argument on a bad one.
  EgomotionRos(ros::NodeHandle nh, ros::NodeHandle pnh);

private:
  void onGradients(const SpatioTemporalGradients::ConstPtr& msg);
  /// One frame through the checks, the estimator and the publishers (onGradients without the
  /// input rate and the diagnostics update).
  void processGradients(const SpatioTemporalGradients::ConstPtr& msg);
  bool onReset(std_srvs::Empty::Request&, std_srvs::Empty::Response&);
  bool ensureEstimator(const SpatioTemporalGradients& msg);
  bool baseToCamera(const SpatioTemporalGradients& msg, Eigen::Isometry3d& T);
  void publish(const SpatioTemporalGradients& msg, const PipelineResult& r);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);
  /// A reconfigure request (already checked against the table): empty, or why it is refused.
  std::string onReconfigure(const EgomotionConfig& c);
  /// With a basis for the camera: the schedule from ~schedule and the motion bounds, within the
  /// `levels` the gradient messages have (a warning names the pyramid_levels the bounds want).
  void planSchedule(int levels);

  ros::NodeHandle nh_, pnh_;
  // Parameters.
  std::string basis_file_, base_frame_, odom_frame_;
  AnalyticBasisConfig analytic_;  ///< the basis without a basis file
  int path_max_poses_ = 1000;
  bool publish_tf_ = true, debug_pointers_ = false, have_mount_ = false;
  Eigen::Isometry3d mount_ = Eigen::Isometry3d::Identity();
  PipelineConfig pipeline_config_;
  MotionBounds motion_bounds_;  ///< the coarse-to-fine start follows them (planSchedule)
  std::vector<LevelIterations> base_schedule_;  ///< the ~schedule parameter, before planSchedule

  ros::Publisher twist_pub_, twist_cov_pub_, odom_pub_, path_pub_, camera_motion_pub_, debug_pub_;
  ros::ServiceServer reset_srv_;
  tf2_ros::TransformBroadcaster tf_pub_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  diagnostic_updater::Updater diag_;
  double min_freq_ = 1.0, max_freq_ = 1000.0;
  std::unique_ptr<RateDiagnostics> rates_;

  // The per-frame policy (estimator, prior, previous frame, time rules, odometry); it holds the
  // previous message while its pyramid views it.
  std::unique_ptr<EgomotionPipeline> pipeline_;
  std::string basis_error_;  // why no estimator could be built (diagnostics)
  /// While the base-to-camera transform is not known yet (tf_static after the first image, as a
  /// bag plays both at once): why, and the latest frame, kept to be the start once it arrives.
  std::string mount_error_;
  SpatioTemporalGradients::ConstPtr waiting_for_mount_;
  std::string refused_for_;  // the camera a basis file was refused for
  FramePyramid view_;        ///< view of the current message
  ros::Time stamp_origin_;   ///< the first message's stamp: the pipeline's stamps count from it
  bool have_origin_ = false;
  std::deque<geometry_msgs::PoseStamped> path_;
  ros::Subscriber sub_;
  ros::SteadyTimer diag_timer_;
  std::unique_ptr<ReconfigureServer<EgomotionConfig>> reconfigure_;

  // Statistics for diagnostics.
  DropCounter drops_{ "egomotion" };
  double last_ms_ = 0.0;
  RecentValues latencies_ms_{ 4096 };  ///< the last 4096 latencies
};
}  // namespace hfr_egomotion
