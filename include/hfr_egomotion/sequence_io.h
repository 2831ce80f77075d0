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

#include <memory>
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

/// A sequence of images with camera, ground-truth poses of base_link and optional depth,
/// whatever its format on disk.
class FrameSource
{
public:
  virtual ~FrameSource() = default;
  const SequenceInfo& info() const { return info_; }
  int size() const { return static_cast<int>(info_.frames.size()); }
  /// 8-bit grey image of frame k; throws SequenceError if unreadable.
  virtual cv::Mat image(int k) const = 0;
  /// Depth of frame k in metres (CV_32F, 0 = none); throws SequenceError without depth.
  virtual cv::Mat depth(int k) const = 0;

protected:
  SequenceInfo info_;
};

/// Reads a sequence folder of the renderer's format.
class SequenceReader : public FrameSource
{
public:
  /// Throws SequenceError with a clear message on a missing or malformed folder.
  explicit SequenceReader(const std::string& dir);
  cv::Mat image(int k) const override;
  cv::Mat depth(int k) const override;

private:
  std::string dir_;
};

/// Reads the Microsoft 7-Scenes folder format: frame-NNNNNN.color.jpg, .depth.png (uint16 mm,
/// 0 = none, approximately registered), .pose.txt (4×4 camera-to-world), camera-intrinsics.txt.
/// There are no timestamps: frame k is at k / fps. base_link is the camera's body frame (REP 103
/// axes at the optical centre: x along the optical axis), so T_base_camera is a pure rotation.
class SevenScenesReader : public FrameSource
{
public:
  SevenScenesReader(const std::string& dir, double fps);
  cv::Mat image(int k) const override;
  cv::Mat depth(int k) const override;

private:
  std::string dir_;
};

/// Opens `dir` in format "render" or "7scenes" (fps used where the format has no stamps).
std::unique_ptr<FrameSource> openSequence(const std::string& dir, const std::string& format, double fps);

/// Path of frame k's file under `sub` ("images" or "depth").
std::string framePath(const std::string& dir, const std::string& sub, int k);

}  // namespace hfr_egomotion
