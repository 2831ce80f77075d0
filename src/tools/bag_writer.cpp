#include "bag_writer.h"
#include "hfr_egomotion/ros/conversions.h"

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include <cstring>

namespace hfr_egomotion
{
namespace
{
const char* const kCameraFrame = "camera_optical_frame";

}  // namespace

struct BagWriter::Impl
{
  rosbag::Bag bag;
  PinholeCamera camera;
  Eigen::Isometry3d T_base_camera;
  bool wrote_static = false;
};

BagWriter::BagWriter(const std::string& path, const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera)
  : impl_(new Impl)
{
  impl_->bag.open(path, rosbag::bagmode::Write);
  impl_->camera = camera;
  impl_->T_base_camera = T_base_camera;
}

BagWriter::~BagWriter()
{
  impl_->bag.close();
}

void BagWriter::write(const SequenceFrame& f, const cv::Mat& image, const cv::Mat& depth, double dt)
{
  const ros::Time stamp(kStampOffset + f.stamp);
  const PinholeCamera& c = impl_->camera;
  if (!impl_->wrote_static)
  {
    tf2_msgs::TFMessage tf;
    geometry_msgs::TransformStamped ts;
    ts.header.stamp = stamp;
    ts.header.frame_id = "base_link";
    ts.child_frame_id = kCameraFrame;
    ts.transform = toTransform(impl_->T_base_camera);
    tf.transforms.push_back(ts);
    impl_->bag.write("/tf_static", stamp, tf);
    impl_->wrote_static = true;
  }
  sensor_msgs::Image img;
  img.header.stamp = stamp;
  img.header.frame_id = kCameraFrame;
  img.header.seq = static_cast<uint32_t>(f.index);
  img.height = static_cast<uint32_t>(image.rows);
  img.width = static_cast<uint32_t>(image.cols);
  img.encoding = "mono8";
  img.step = img.width;
  img.data.resize(static_cast<size_t>(img.step) * img.height);
  for (int r = 0; r < image.rows; ++r)
    std::memcpy(&img.data[static_cast<size_t>(r) * img.step], image.ptr(r), img.width);
  impl_->bag.write("/camera/image_raw", stamp, img);

  sensor_msgs::CameraInfo info;
  info.header = img.header;
  info.width = img.width;
  info.height = img.height;
  info.distortion_model = "plumb_bob";
  info.D.assign(5, 0.0);
  info.K = { c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0 };
  info.R = { 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0 };
  info.P = { c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0 };
  impl_->bag.write("/camera/camera_info", stamp, info);

  if (!depth.empty())
  {
    sensor_msgs::Image d;
    d.header = img.header;
    d.height = img.height;
    d.width = img.width;
    d.encoding = "32FC1";
    d.step = img.width * 4;
    d.data.resize(static_cast<size_t>(d.step) * d.height);
    for (int r = 0; r < depth.rows; ++r)
    {
      const float* src = depth.ptr<float>(r);
      float* dst = reinterpret_cast<float*>(&d.data[static_cast<size_t>(r) * d.step]);
      for (int col = 0; col < depth.cols; ++col)
        dst[col] = src[col] > 0.0f ? src[col] : std::numeric_limits<float>::quiet_NaN();  // REP 118
    }
    impl_->bag.write("/camera/depth/image", stamp, d);
  }

  nav_msgs::Odometry odom;
  odom.header.stamp = stamp;
  odom.header.frame_id = "odom";
  odom.child_frame_id = "base_link";
  odom.pose.pose = toPose(f.T_odom_base);
  // Mean velocity over the frame interval ending here, in base_link (doc/design.md).
  const Vector6d v = dt > 0.0 ? Vector6d(f.motion / dt) : Vector6d::Zero();
  odom.twist.twist.linear.x = v[0];
  odom.twist.twist.linear.y = v[1];
  odom.twist.twist.linear.z = v[2];
  odom.twist.twist.angular.x = v[3];
  odom.twist.twist.angular.y = v[4];
  odom.twist.twist.angular.z = v[5];
  // Ground truth is exact up to rendering; a tiny diagonal keeps consumers' inverses finite.
  for (int i = 0; i < 6; ++i)
  {
    odom.pose.covariance[static_cast<size_t>(7 * i)] = 1e-12;
    odom.twist.covariance[static_cast<size_t>(7 * i)] = 1e-12;
  }
  impl_->bag.write("/ground_truth/odom", stamp, odom);
}
}  // namespace hfr_egomotion
