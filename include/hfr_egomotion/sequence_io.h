/// @file sequence_io.h
/// @brief The sequence folder format written by the renderer and read by the tools.
///
/// ```
/// SEQ/sequence.json      format "hfr_egomotion_sequence", version, frames, fps, width, height,
///                        intrinsics {fx, fy, cx, cy}, T_base_camera (16 numbers, row-major),
///                        scene, trajectory, seed, noise_sigma_dn, brightness_jitter, has_depth
/// SEQ/frames.csv         index,stamp,x,y,z,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz : pose of base_link
///                        in odom, and the ground-truth per-frame motion log(T_{k-1}⁻¹ T_k) of
///                        base_link (metres, radians over the interval ending at frame k; zero
///                        for frame 0). Velocity = motion / (stamp_k − stamp_{k−1}).
/// SEQ/images/NNNNNN.png  8-bit grey image of frame NNNNNN
/// SEQ/depth/NNNNNN.png   16-bit depth along the optical axis in millimetres, 0 = none (optional)
/// ```
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "hfr_egomotion/camera.h"
#include "hfr_egomotion/geometry.h"

namespace hfr_egomotion
{
class SequenceError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

struct SequenceFrame
{
  int index = 0;
  double stamp = 0.0;
  Eigen::Isometry3d T_odom_base = Eigen::Isometry3d::Identity();
  Vector6d motion = Vector6d::Zero();
};

struct SequenceInfo
{
  PinholeCamera camera;
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
  double fps = 0.0;
  std::string scene;
  std::string trajectory;
  uint64_t seed = 0;
  double noise_sigma_dn = 0.0;
  double brightness_jitter = 0.0;
  bool has_depth = false;
  std::vector<SequenceFrame> frames;
};

/// Writes a sequence folder frame by frame.
class SequenceWriter
{
public:
  /// Creates DIR (and images/, depth/ when with_depth); throws SequenceError.
  SequenceWriter(const std::string& dir, SequenceInfo info);
  /// Appends frame `f` (its index must be the next one) with its image and optional depth (m).
  void add(const SequenceFrame& f, const cv::Mat& image8, const cv::Mat& depth_m = cv::Mat());
  /// Writes sequence.json and frames.csv; called by the destructor if not called before.
  void finish();
  ~SequenceWriter();

private:
  std::string dir_;
  SequenceInfo info_;
  bool finished_ = false;
};

/// Reads a sequence folder.
class SequenceReader
{
public:
  /// Throws SequenceError with a clear message on a missing or malformed folder.
  explicit SequenceReader(const std::string& dir);
  const SequenceInfo& info() const { return info_; }
  int size() const { return static_cast<int>(info_.frames.size()); }
  /// 8-bit grey image of frame k; throws SequenceError if unreadable.
  cv::Mat image(int k) const;
  /// Depth of frame k in metres (CV_32F, 0 = none); throws SequenceError without depth.
  cv::Mat depth(int k) const;

private:
  std::string dir_;
  SequenceInfo info_;
};

/// Path of frame k's file under `sub` ("images" or "depth").
std::string framePath(const std::string& dir, const std::string& sub, int k);

}  // namespace hfr_egomotion
