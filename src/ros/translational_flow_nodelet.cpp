// hfr_egomotion/TranslationalFlowNodelet: gradients + the egomotion's camera motion (exact-time
// pairs) to the translational flow against a reference frame reference_gap estimates back.
//
// Threading: the synchronizer's callbacks and the diagnostics timer arrive on the nodelet's
// single-threaded queue, so state needs no lock.
#include <chrono>
#include <memory>

#include <diagnostic_updater/diagnostic_updater.h>
#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <opencv2/core/utility.hpp>

#include "depth_common.h"
#include "ros_common.h"
#include "glue_nodelet.h"
#include "hfr_egomotion/runtime/geometry.h"

namespace hfr_egomotion
{
class TranslationalFlowRos
{
public:
  TranslationalFlowRos(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), drops_("translational flow"), diag_(nh, pnh, diagnosticsName(pnh, "translational flow"))
  {
    const auto& T = translationalFlowNodeletParameters();
    config_ = readDepthConfig(pnh_, T, "translational flow");
    readChecked(pnh_, T, "expected_min_rate", min_freq_);
    readChecked(pnh_, T, "expected_max_rate", max_freq_);
    if (!(max_freq_ >= min_freq_))
      throw std::invalid_argument("~expected_max_rate must be at least ~expected_min_rate");
    // The dense flow runs on the nodelet's thread alone: OpenCV's worker pool (DIS's parallel
    // loops) spins between frames and costs more CPU than it saves at 256x256. Process-wide, so
    // every OpenCV call of the manager is single-threaded from here on.
    cv::setNumThreads(1);
    diag_.setHardwareID("none");
    if (config_.measurement == "direct")
    {
      // The direct measurement needs no dense flow: DepthMapNodelet reads the gradients itself.
      ROS_WARN("translational flow: ~measurement is direct, so this nodelet has nothing to do and subscribes to "
               "nothing (DepthMapNodelet measures from the gradients itself)");
      return;
    }
    flow_.reset(new DenseFlow(config_));
    policy_.reset(new ReferencePolicy(config_));
    rates_.reset(new RateDiagnostics(min_freq_, max_freq_, diag_));
    diag_.add("flow", this, &TranslationalFlowRos::diagnose);
    flow_pub_ = nh_.advertise<sensor_msgs::Image>("flow/translational", 5);
    colour_pub_ = nh_.advertise<sensor_msgs::Image>("flow/translational/image", 2);
    motion_pub_ = nh_.advertise<CameraMotion>("flow/translational/motion", 5);
    info_pub_ = nh_.advertise<sensor_msgs::CameraInfo>("flow/camera_info", 5);
    grad_sub_.subscribe(nh_, "gradients", 20);
    motion_sub_.subscribe(nh_, "egomotion/camera_motion", 20);
    sync_.reset(new message_filters::TimeSynchronizer<SpatioTemporalGradients, CameraMotion>(grad_sub_, motion_sub_, 20));
    sync_->registerCallback(&TranslationalFlowRos::onPair, this);
    diag_timer_ = diagnosticsTimer(nh_, diag_);
  }

private:
  void onPair(const SpatioTemporalGradients::ConstPtr& g, const CameraMotion::ConstPtr& m)
  {
    rates_->in.tick();
    PyramidLevel level;
    PinholeCamera cam;
    if (!levelOfMessage(*g, config_.level, level, cam, drops_))
      return;
    const int W = cam.width, H = cam.height;
    try
    {
      // The 8-bit image only where it is used: a new reference or an update.
      const double stamp = g->header.stamp.toSec();
      if (g->frame_interval == 0.0 || !chain_.add(stamp, fromMessage(*m)) ||
          chain_.reference().size() != level.blurred.size())
      {
        if (chain_.started())
          ++restarts_;
        toFlowImage(level.blurred, cur8_);
        chain_.start(stamp, cur8_);
        policy_->reset();
        return;
      }
      if (!policy_->due(chain_))
        return;
      toFlowImage(level.blurred, cur8_);
      const auto t0 = std::chrono::steady_clock::now();
      const RelativeMotion& motion = chain_.motion();
      last_gap_ = motion.frames;
      flow_->compute(cur8_, chain_.reference(), dense_);
      sensor_msgs::ImagePtr out(new sensor_msgs::Image);
      out->header = g->header;
      out->encoding = sensor_msgs::image_encodings::TYPE_32FC2;
      out->width = static_cast<uint32_t>(W);
      out->height = static_cast<uint32_t>(H);
      out->step = out->width * 8;
      out->data.resize(static_cast<size_t>(out->step) * out->height);
      cv::Mat trans(H, W, CV_32FC2, out->data.data());
      // The flow's own rotation correction goes with it to DepthMapNodelet.
      RelativeMotion used = motion;
      last_ = translationalFlow(dense_, level, cam, motion.T, config_, trans, &used.T);
      last_.refined = refineAlongEpipolar(cur8_, chain_.reference(), level, cam, used.T, config_, trans, &used.T);
      last_correction_deg_ = logSO3(motion.T.linear().transpose() * used.T.linear()).norm() * 180.0 / M_PI;
      policy_->measured(last_.median_px, motion);
      times_.add(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      ++updates_;
      CameraMotionPtr mm(new CameraMotion);
      mm->header = g->header;
      mm->dofs = m->dofs;
      toMessage(used, *mm);
      info_pub_.publish(levelCameraInfo(g->header, cam));
      motion_pub_.publish(mm);
      if (colour_pub_.getNumSubscribers() > 0)
      {
        sensor_msgs::ImagePtr c(new sensor_msgs::Image);
        cv::Mat bgr;
        flowToColour(trans, 4.0, bgr);
        c->header = g->header;
        c->encoding = sensor_msgs::image_encodings::BGR8;
        c->width = static_cast<uint32_t>(W);
        c->height = static_cast<uint32_t>(H);
        c->step = c->width * 3;
        c->data.assign(bgr.data, bgr.data + bgr.total() * 3);
        colour_pub_.publish(c);
      }
      flow_pub_.publish(out);
      rates_->out.tick();
      chain_.start(stamp, cur8_);
    }
    catch (const std::exception& e)
    {
      drops_.drop("internal error", e.what());
      chain_.clear();
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    drops_.report(stat);
    const double px = last_.pixels > 0 ? last_.pixels : 1;
    stat.add("updates", updates_);
    stat.add("restarts", restarts_);
    stat.add("reference gap (frames, last)", last_gap_);
    stat.add("translational flow median (px, last)", last_.median_px);
    stat.add("measured fraction", last_.measured / px);
    stat.add("textureless fraction", last_.textureless / px);
    stat.add("off epipolar fraction", last_.off_epipolar / px);
    stat.add("refined along the epipolar lines fraction", last_.refined / px);
    stat.add("rotation correction (deg, last)", last_correction_deg_);
    reportUpdateTimes(times_, stat);
  }

  ros::NodeHandle nh_, pnh_;
  DepthConfig config_;
  double min_freq_ = 1.0, max_freq_ = 1000.0;
  std::unique_ptr<DenseFlow> flow_;
  ReferenceChain chain_;
  std::unique_ptr<ReferencePolicy> policy_;
  cv::Mat cur8_, dense_;
  FlowCounts last_;
  RecentValues times_{ 1024 };
  uint64_t updates_ = 0, restarts_ = 0;
  int last_gap_ = 0;
  double last_correction_deg_ = 0.0;  ///< the last update's turn of the estimate's rotation (flow and brightness)
  DropCounter drops_;
  diagnostic_updater::Updater diag_;
  std::unique_ptr<RateDiagnostics> rates_;
  ros::Publisher flow_pub_, colour_pub_, motion_pub_, info_pub_;
  message_filters::Subscriber<SpatioTemporalGradients> grad_sub_;
  message_filters::Subscriber<CameraMotion> motion_sub_;
  std::unique_ptr<message_filters::TimeSynchronizer<SpatioTemporalGradients, CameraMotion>> sync_;
  ros::SteadyTimer diag_timer_;
};

/// Gradients + camera motion to translational flow. Threading: single-threaded callback queue.
class TranslationalFlowNodelet : public GlueNodelet<TranslationalFlowRos>
{
public:
  TranslationalFlowNodelet() : GlueNodelet("TranslationalFlowNodelet") {}
};
}  // namespace hfr_egomotion

PLUGINLIB_EXPORT_CLASS(hfr_egomotion::TranslationalFlowNodelet, nodelet::Nodelet)
