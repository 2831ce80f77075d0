// Shared by the depth nodelets: their update times' report, CameraMotion messages to and from the depth
// stages' motion, a level's camera_info, and the depth parameter reading.
#pragma once

#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>

#include <opencv2/core.hpp>
#include <ros/node_handle.h>
#include <sensor_msgs/CameraInfo.h>

#include "hfr_egomotion/CameraMotion.h"
#include "hfr_egomotion/SpatioTemporalGradients.h"
#include "hfr_egomotion/depth/depth_config.h"
#include "hfr_egomotion/depth/translational_flow.h"
#include "hfr_egomotion/ros/conversions.h"
#include "hfr_egomotion/ros/parameter_tables.h"
#include "parameters.h"
#include "ros_common.h"

namespace hfr_egomotion
{
/// A depth stage's times per update (the last 1024) in its diagnostics.
inline void reportUpdateTimes(const RecentValues& ms, diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  stat.add("ms per update (last)", ms.last());
  stat.add("ms per update (median)", ms.median());
  stat.add("ms per update (mean)", ms.mean());
}

inline RelativeMotion fromMessage(const CameraMotion& m)
{
  RelativeMotion r;
  const auto& t = m.motion.translation;
  const auto& q = m.motion.rotation;
  r.T = Eigen::Isometry3d::Identity();
  r.T.linear() = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  r.T.translation() = Eigen::Vector3d(t.x, t.y, t.z);
  for (int i = 0; i < 36; ++i)
    r.covariance(i / 6, i % 6) = m.covariance[static_cast<size_t>(i)];
  r.dt = m.dt;
  r.valid = m.valid;
  r.frames = 1;
  return r;
}

inline void toMessage(const RelativeMotion& r, CameraMotion& m)
{
  m.dt = r.dt;
  m.motion = toTransform(r.T);
  for (int i = 0; i < 36; ++i)
    m.covariance[static_cast<size_t>(i)] = r.covariance(i / 6, i % 6);
  m.valid = r.valid;
}

/// Views (no copy) of pyramid level `l` of a gradient message and that level's intrinsics;
/// false, the frame dropped and counted in `drops` with the reason, when the message does not
/// carry that level's image and gradients.
inline bool levelOfMessage(const SpatioTemporalGradients& g, int l, PyramidLevel& level, PinholeCamera& cam,
                           DropCounter& drops)
{
  if (static_cast<int>(g.levels.size()) <= l)
  {
    drops.drop("invalid input", "the gradient message has no pyramid level " + std::to_string(l) + " (~level)");
    return false;
  }
  const GradientLevel& lv = g.levels[static_cast<size_t>(l)];
  const size_t n = static_cast<size_t>(lv.width) * lv.height;
  if (n == 0 || lv.blurred.size() != n || lv.gx.size() != n || lv.gy.size() != n)
  {
    drops.drop("invalid input", "pyramid level " + std::to_string(l) +
                                    " carries no image and gradients (set the gradient nodelet's "
                                    "~first_gradient_level to at most ~level)");
    return false;
  }
  const int W = static_cast<int>(lv.width), H = static_cast<int>(lv.height);
  level.blurred = cv::Mat(H, W, CV_32F, const_cast<float*>(lv.blurred.data()));
  level.gx = cv::Mat(H, W, CV_32F, const_cast<float*>(lv.gx.data()));
  level.gy = cv::Mat(H, W, CV_32F, const_cast<float*>(lv.gy.data()));
  cam.width = W;
  cam.height = H;
  cam.fx = lv.fx;
  cam.fy = lv.fy;
  cam.cx = lv.cx;
  cam.cy = lv.cy;
  return true;
}

/// The level's pinhole camera_info (no distortion: the gradients are of a rectified image).
inline sensor_msgs::CameraInfo levelCameraInfo(const std_msgs::Header& header, const PinholeCamera& c)
{
  sensor_msgs::CameraInfo info;
  info.header = header;
  info.width = static_cast<uint32_t>(c.width);
  info.height = static_cast<uint32_t>(c.height);
  info.distortion_model = "plumb_bob";
  info.D.assign(5, 0.0);
  info.K = { c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1 };
  info.R = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
  info.P = { c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0 };
  return info;
}

/// The depth parameters of a depth nodelet: those of the file ~depth_config (config/depth.yaml's
/// format; empty: the defaults), then each one set in the private namespace, all checked against
/// the table; throws std::invalid_argument naming a bad one. Warns once about unknown names.
inline DepthConfig readDepthConfig(const ros::NodeHandle& pnh, const std::vector<ParameterSpec>& table,
                                   const std::string& who)
{
  warnUnknownParameters(pnh, table, who);
  std::string file;
  readChecked(pnh, table, "depth_config", file);
  DepthConfig c = file.empty() ? DepthConfig() : loadDepthConfig(file);
  const DepthConfig base = c;
  for (const ParameterSpec& p : depthParameters(base))
  {
    std::string bad;
    if (p.type == ParameterType::Text)
    {
      std::string v = p.default_value;
      readChecked(pnh, table, p.name, v);
      bad = setDepthParameter(c, p.name, v);
    }
    else if (p.type == ParameterType::Integer)
    {
      int v = std::stoi(p.default_value);
      readChecked(pnh, table, p.name, v);
      bad = setDepthParameter(c, p.name, static_cast<double>(v));
    }
    else
    {
      double v = std::stod(p.default_value);
      readChecked(pnh, table, p.name, v);
      bad = setDepthParameter(c, p.name, v);
    }
    if (!bad.empty())
      throw std::invalid_argument("~" + bad);
  }
  const std::string err = c.validate();
  if (!err.empty())
    throw std::invalid_argument("~" + err);
  return c;
}
}  // namespace hfr_egomotion
