// hfr_egomotion/DepthMapNodelet: translational flow + its reference motion + the level's
// camera_info (exact-time triples from TranslationalFlowNodelet), or, with ~measurement direct,
// gradients + the egomotion's camera motion (exact-time pairs, measured directly), to the
// per-pixel inverse-depth map: depth/image (32FC1 m, NaN unknown, REP 118), depth/variance (32FC1 m²), depth/camera_info,
// and the confident pixels as a PCL cloud on depth/points (lazy), optionally voxel-filtered.
// The only translation unit of the package that includes PCL.
//
// Threading: the synchronizer's callbacks and the diagnostics timer arrive on the nodelet's
// single-threaded queue, so state needs no lock.
#include <chrono>
#include <cmath>
#include <memory>

#include <boost/make_shared.hpp>
#include <diagnostic_updater/diagnostic_updater.h>
#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <nodelet/nodelet.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl_ros/point_cloud.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include "depth_common.h"
#include "hfr_egomotion/depth/depth_cloud.h"
#include "hfr_egomotion/depth/depth_pipeline.h"
#include "hfr_egomotion/depth/inverse_depth_map.h"
#include "ros_common.h"
#include "glue_nodelet.h"

namespace hfr_egomotion
{
using Cloud = pcl::PointCloud<pcl::PointXYZI>;

class DepthMapRos
{
public:
  DepthMapRos(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), drops_("depth"), diag_(nh, pnh, diagnosticsName(pnh, "depth"))
  {
    const auto& T = depthMapNodeletParameters();
    config_ = readDepthConfig(pnh_, T, "depth");
    readChecked(pnh_, T, "expected_min_rate", min_freq_);
    readChecked(pnh_, T, "expected_max_rate", max_freq_);
    readChecked(pnh_, T, "voxel_leaf_size", voxel_leaf_);
    if (!(max_freq_ >= min_freq_))
      throw std::invalid_argument("~expected_max_rate must be at least ~expected_min_rate");
    direct_ = config_.measurement == "direct";
    if (direct_)
      pipeline_.reset(new DepthPipeline(config_));
    else
      map_.reset(new InverseDepthMap(config_));
    diag_.setHardwareID("none");
    rates_.reset(new RateDiagnostics(min_freq_, max_freq_, diag_));
    diag_.add("map", this, &DepthMapRos::diagnose);
    depth_pub_ = nh_.advertise<sensor_msgs::Image>("depth/image", 5);
    var_pub_ = nh_.advertise<sensor_msgs::Image>("depth/variance", 5);
    info_pub_ = nh_.advertise<sensor_msgs::CameraInfo>("depth/camera_info", 5);
    cloud_pub_ = nh_.advertise<Cloud>("depth/points", 2);
    if (voxel_leaf_ > 0.0)
      filtered_pub_ = nh_.advertise<Cloud>("depth/points_filtered", 2);
    if (direct_)
    {
      grad_sub_.subscribe(nh_, "gradients", 20);
      frame_motion_sub_.subscribe(nh_, "egomotion/camera_motion", 20);
      direct_sync_.reset(new DirectSync(grad_sub_, frame_motion_sub_, 20));
      direct_sync_->registerCallback(&DepthMapRos::onPair, this);
    }
    else
    {
      flow_sub_.subscribe(nh_, "flow/translational", 10);
      motion_sub_.subscribe(nh_, "flow/translational/motion", 10);
      info_sub_.subscribe(nh_, "flow/camera_info", 10);
      sync_.reset(new Sync(flow_sub_, motion_sub_, info_sub_, 10));
      sync_->registerCallback(&DepthMapRos::onTriple, this);
    }
    diag_timer_ = diagnosticsTimer(nh_, diag_);
  }

private:
  using Sync = message_filters::TimeSynchronizer<sensor_msgs::Image, CameraMotion, sensor_msgs::CameraInfo>;
  using DirectSync = message_filters::TimeSynchronizer<SpatioTemporalGradients, CameraMotion>;

  const InverseDepthMap& map() const { return direct_ ? pipeline_->map() : *map_; }

  /// measurement direct: the frame's gradients and its motion from the previous frame.
  void onPair(const SpatioTemporalGradients::ConstPtr& g, const CameraMotion::ConstPtr& m)
  {
    rates_->in.tick();
    PyramidLevel level;
    PinholeCamera cam;
    if (!levelOfMessage(*g, config_.level, level, cam, drops_))
      return;
    try
    {
      const RelativeMotion motion = fromMessage(*m);
      const auto t0 = std::chrono::steady_clock::now();
      // A first frame (frame_interval 0) has no motion: the map starts there.
      const DepthFrameResult r = pipeline_->process(g->header.stamp.toSec(), level, cam,
                                                    g->frame_interval == 0.0 ? nullptr : &motion);
      if (r.restarted && have_map_)
        ++resets_;
      if (!r.updated)
        return;
      times_.add(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      if (r.measured)
        last_ = r.depth;
      last_flow_ = r.flow;
      ++updates_;
      have_map_ = true;
      publish(g->header, levelCameraInfo(g->header, cam), cam);
    }
    catch (const std::exception& e)
    {
      drops_.drop("internal error", e.what());
      pipeline_->reset();
      have_map_ = false;
    }
  }

  void onTriple(const sensor_msgs::Image::ConstPtr& flow, const CameraMotion::ConstPtr& m,
                const sensor_msgs::CameraInfo::ConstPtr& info)
  {
    rates_->in.tick();
    if (flow->encoding != sensor_msgs::image_encodings::TYPE_32FC2 || flow->width != info->width ||
        flow->height != info->height || flow->step != flow->width * 8 ||
        flow->data.size() != static_cast<size_t>(flow->step) * flow->height || !(info->K[0] > 0.0) ||
        !(info->K[4] > 0.0))
    {
      drops_.drop("invalid input", "translational flow must be 32FC2 of camera_info's size, with its intrinsics");
      return;
    }
    PinholeCamera cam;
    cam.width = static_cast<int>(info->width);
    cam.height = static_cast<int>(info->height);
    cam.fx = info->K[0];
    cam.fy = info->K[4];
    cam.cx = info->K[2];
    cam.cy = info->K[5];
    const cv::Mat f(cam.height, cam.width, CV_32FC2, const_cast<uint8_t*>(flow->data.data()));
    const RelativeMotion motion = fromMessage(*m);
    try
    {
      // The flow's reference must be the frame the map is in; else the map starts again.
      const double ref = flow->header.stamp.toSec() - motion.dt;
      if (have_map_ && std::abs(ref - map_stamp_) > 1e-6)
      {
        ++resets_;
        map_->reset();
      }
      const auto t0 = std::chrono::steady_clock::now();
      if (motion.valid)
        last_ = map_->update(f, cam, motion.T, motion.covariance);
      else
        map_->predict(cam, motion.T);
      times_.add(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      ++updates_;
      have_map_ = true;
      map_stamp_ = flow->header.stamp.toSec();
      publish(flow->header, *info, cam);
    }
    catch (const std::exception& e)
    {
      drops_.drop("internal error", e.what());
      map_->reset();
      have_map_ = false;
    }
  }

  static sensor_msgs::ImagePtr floatImage(const std_msgs::Header& h, const cv::Mat& m)
  {
    sensor_msgs::ImagePtr out(new sensor_msgs::Image);
    out->header = h;
    out->encoding = sensor_msgs::image_encodings::TYPE_32FC1;
    out->width = static_cast<uint32_t>(m.cols);
    out->height = static_cast<uint32_t>(m.rows);
    out->step = out->width * 4;
    out->data.resize(static_cast<size_t>(out->step) * out->height);
    cv::Mat view(m.rows, m.cols, CV_32F, out->data.data());
    m.copyTo(view);
    return out;
  }

  void publish(const std_msgs::Header& header, const sensor_msgs::CameraInfo& info, const PinholeCamera& cam)
  {
    map().depthImage(depth_, &depth_var_);
    depth_pub_.publish(floatImage(header, depth_));
    var_pub_.publish(floatImage(header, depth_var_));
    sensor_msgs::CameraInfoPtr ci(new sensor_msgs::CameraInfo(info));
    ci->header = header;
    info_pub_.publish(ci);
    const bool want_filtered = voxel_leaf_ > 0.0 && filtered_pub_.getNumSubscribers() > 0;
    if (cloud_pub_.getNumSubscribers() == 0 && !want_filtered)
      return;
    // ROS 1 publishes boost::shared_ptr (PCL 1.13's own Ptr is std::shared_ptr): a subscriber of
    // this type in the same manager gets this very cloud, without serialisation.
    boost::shared_ptr<Cloud> cloud = boost::make_shared<Cloud>();
    pcl_conversions::toPCL(header, cloud->header);
    appendConfidentPoints(depth_, depth_var_, cam, *cloud);
    points_ = cloud->size();
    if (want_filtered)
    {
      pcl::VoxelGrid<pcl::PointXYZI> grid;
      grid.setInputCloud(Cloud::ConstPtr(new Cloud(*cloud)));
      grid.setLeafSize(static_cast<float>(voxel_leaf_), static_cast<float>(voxel_leaf_), static_cast<float>(voxel_leaf_));
      boost::shared_ptr<Cloud> filtered = boost::make_shared<Cloud>();
      grid.filter(*filtered);
      filtered->header = cloud->header;
      filtered_pub_.publish(filtered);
    }
    if (cloud_pub_.getNumSubscribers() > 0)
      cloud_pub_.publish(cloud);
    rates_->out.tick();
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    drops_.report(stat);
    const double px = last_.pixels > 0 ? last_.pixels : 1;
    stat.add("measurement", config_.measurement);
    stat.add("updates", updates_);
    stat.add("resets", resets_);
    if (direct_)
    {
      const double fpx = last_flow_.pixels > 0 ? last_flow_.pixels : 1;
      stat.add("textureless fraction", last_flow_.textureless / fpx);
      stat.add("no photometric match fraction", last_flow_.no_match / fpx);
    }
    stat.add("measured fraction", (last_.updated + last_.initialised + last_.restarted) / px);
    stat.add("confident fraction", last_.confident / px);
    stat.add("with depth fraction", last_.with_state / px);
    stat.add("gated fraction", last_.gated / px);
    stat.add("near focus of expansion fraction", last_.near_focus / px);
    stat.add("cloud points", points_);
    reportUpdateTimes(times_, stat);
  }

  ros::NodeHandle nh_, pnh_;
  DepthConfig config_;
  double min_freq_ = 1.0, max_freq_ = 1000.0, voxel_leaf_ = 0.0;
  bool direct_ = false;
  std::unique_ptr<InverseDepthMap> map_;       ///< measurement flow
  std::unique_ptr<DepthPipeline> pipeline_;    ///< measurement direct: reference chain, policy and map
  FlowCounts last_flow_;
  bool have_map_ = false;
  double map_stamp_ = 0.0;
  cv::Mat depth_, depth_var_;
  DepthCounts last_;
  RecentValues times_{ 1024 };
  uint64_t updates_ = 0, resets_ = 0, points_ = 0;
  DropCounter drops_;
  diagnostic_updater::Updater diag_;
  std::unique_ptr<RateDiagnostics> rates_;
  ros::Publisher depth_pub_, var_pub_, info_pub_, cloud_pub_, filtered_pub_;
  message_filters::Subscriber<sensor_msgs::Image> flow_sub_;
  message_filters::Subscriber<CameraMotion> motion_sub_;
  message_filters::Subscriber<sensor_msgs::CameraInfo> info_sub_;
  std::unique_ptr<Sync> sync_;
  message_filters::Subscriber<SpatioTemporalGradients> grad_sub_;
  message_filters::Subscriber<CameraMotion> frame_motion_sub_;
  std::unique_ptr<DirectSync> direct_sync_;
  ros::SteadyTimer diag_timer_;
};

/// Translational flow to the depth map. Threading: single-threaded callback queue.
class DepthMapNodelet : public GlueNodelet<DepthMapRos>
{
public:
  DepthMapNodelet() : GlueNodelet("DepthMapNodelet") {}
};
}  // namespace hfr_egomotion

PLUGINLIB_EXPORT_CLASS(hfr_egomotion::DepthMapNodelet, nodelet::Nodelet)
