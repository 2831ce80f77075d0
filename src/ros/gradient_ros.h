// ROS glue of the gradient stage: camera in, SpatioTemporalGradients out.
//
// Threading: callbacks (images, camera_infos, the diagnostics timer) arrive on one single-threaded queue
// (the nodelet's getNodeHandle()), so the members need no lock except the visualisation
// publisher's set-up, guarded by connect_mutex_.
#pragma once

#include <atomic>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <image_transport/camera_common.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <std_msgs/String.h>

#include "hfr_egomotion/SpatioTemporalGradients.h"
#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/gradients.h"
#include "ros_common.h"

namespace hfr_egomotion
{
class GradientRos
{
public:
  /// Reads parameters from `pnh`; throws std::invalid_argument on a bad one.
  GradientRos(ros::NodeHandle nh, ros::NodeHandle pnh);

private:
  void onImage(const sensor_msgs::ImageConstPtr& img, const sensor_msgs::CameraInfoConstPtr& info);
  /// Each image with the camera_info of the same stamp, in either order of arrival: an image
  /// waits while fewer than kPairing images came after it (then it is dropped, "no camera_info"),
  /// a camera_info among the last kPairing. message_filters' ExactTime (image_transport's CameraSubscriber)
  /// drops every incomplete pair older than the last pair it completed, so on a looping bag it
  /// lost the first frame of each loop whenever that frame's camera_info came in before the
  /// previous loop's last image (two connections, no order between them).
  void onImageOnly(const sensor_msgs::ImageConstPtr& img);
  void onInfo(const sensor_msgs::CameraInfoConstPtr& info);
  static constexpr size_t kPairing = 20;
  std::deque<std::pair<uint64_t, sensor_msgs::ImageConstPtr>> unpaired_images_;  ///< (arrival, image)
  uint64_t image_arrivals_ = 0;
  std::deque<sensor_msgs::CameraInfoConstPtr> unpaired_infos_;
  void connectVisualisation();
  void publishVisualisation(const SpatioTemporalGradients& cur);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);

  ros::NodeHandle nh_, pnh_;
  int downsample_ = 1;
  int levels_ = 2;
  int first_gradient_level_ = 0;
  bool rectify_ = false;
  bool debug_pointers_ = false;

  image_transport::ImageTransport it_;
  image_transport::Subscriber image_sub_;
  ros::Subscriber info_sub_;
  ros::SteadyTimer diag_timer_;
  ros::Publisher pub_;
  ros::Publisher debug_pub_;
  std::mutex connect_mutex_;
  image_transport::Publisher vis_pub_;
  std::atomic<bool> vis_wanted_{ false };

  diagnostic_updater::Updater diag_;
  double min_freq_ = 1.0, max_freq_ = 1000.0;
  std::unique_ptr<RateDiagnostics> rates_;

  cv::Mat gray_, small_, rectified_, map_x_, map_y_;
  sensor_msgs::CameraInfo map_info_;  ///< camera_info the rectification maps were made for
  bool warned_distortion_ = false;
  bool rectifyInto(const sensor_msgs::CameraInfo& info, PinholeCamera& cam, std::string& why);
  PyramidScratch scratch_;
  std::vector<PyramidLevel> views_;
  SpatioTemporalGradients::ConstPtr last_;
  /// Published messages, refilled once every other holder released them (pooledMessage).
  static constexpr size_t kPoolSize = 6;
  uint64_t pool_misses_ = 0;
  std::vector<SpatioTemporalGradients::Ptr> pool_;
  SpatioTemporalGradients::Ptr pooledMessage();
  ros::Time last_stamp_;
  DropCounter drops_{ "gradients" };
  double last_ms_ = 0.0;
  uint64_t received_ = 0, published_ = 0;
};
}  // namespace hfr_egomotion
