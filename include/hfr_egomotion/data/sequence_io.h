/// @file sequence_io.h
/// @brief The sequence folder format written by the renderer and read by the tools, and the
/// readers of public datasets (7-Scenes, TUM RGB-D, KITTI odometry, EuRoC MAV).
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

#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/geometry.h"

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
  /// base_link stands on the ground (odom's z = 0 plane): the mount's height is the camera's
  /// height above the ground (a ground-plane basis applies). False when unknown.
  bool base_on_ground = false;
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

/// A time-stamped pose of a ground-truth trajectory.
struct StampedPose
{
  double stamp = 0.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

/// Pose at time `t` from `samples` sorted by stamp: linear in translation and slerp in rotation
/// between the two samples that bracket `t` (a sample at exactly `t` is returned as is). Returns
/// false, leaving `out` untouched, when `t` lies outside the samples' span or the bracketing
/// samples are more than `max_gap_s` seconds apart.
bool interpolatePose(const std::vector<StampedPose>& samples, double t, double max_gap_s, Eigen::Isometry3d& out);

/// Reads a trajectory in the TUM format: one "stamp tx ty tz qx qy qz qw" line per pose (seconds,
/// metres, unit quaternion; '#' lines are comments), sorted by stamp on return. A stamp above
/// 1e12 is taken to be in nanoseconds (as in some EuRoC conversions). Throws SequenceError
/// naming the file and line of a malformed line.
std::vector<StampedPose> readTumTrajectory(const std::string& path);

/// Precomputed remap from images of a radial-tangential camera (OpenCV's model, coefficients
/// k1 k2 p1 p2 [k3]) to the pinhole camera with the same fx, fy, cx, cy: no new camera matrix
/// is chosen, so the undistorted image keeps the size and intrinsics and may show a black rim
/// where the distorted image does not reach (pincushion) or lose the periphery (barrel).
class Undistorter
{
public:
  /// No remap: apply() returns its input.
  Undistorter() = default;
  /// Builds CV_32FC1 maps for `cam`'s size; all-zero coefficients give no remap.
  Undistorter(const PinholeCamera& cam, const std::vector<double>& coefficients);
  bool active() const { return !map_x_.empty(); }
  const std::vector<double>& coefficients() const { return coefficients_; }
  /// Undistorted image (bilinear; nearest neighbour for depth, where blending edges would
  /// invent depths); pixels that map outside the input are 0.
  cv::Mat apply(const cv::Mat& distorted, bool nearest = false) const;

private:
  std::vector<double> coefficients_;
  cv::Mat map_x_, map_y_;
};

/// Reads a TUM RGB-D sequence folder (rgbd_dataset_freiburg*):
///
/// ```
/// DIR/rgb.txt          "stamp filename" per image (seconds; '#' lines are comments)
/// DIR/groundtruth.txt  "stamp tx ty tz qx qy qz qw": optical-frame pose of the camera in the
///                      world (readTumTrajectory), typically at 100 Hz from motion capture
/// DIR/camera.txt       (or calibration.txt) one line "fx fy cx cy [k1 k2 p1 p2 [k3]]", the
///                      intrinsics of the colour camera and OpenCV's radial-tangential
///                      coefficients (TUM's d0..d4). The dataset publishes these on its web
///                      page, not in the folder, and they differ between freiburg1/2/3, so the
///                      file is required and there is no default.
/// DIR/depth.txt        optional: "stamp filename" per 16-bit depth PNG, 5000 per metre, 0 = none
/// ```
///
/// Each image gets the ground-truth pose interpolated at its stamp (interpolatePose); images
/// outside the ground truth's span or in a gap longer than `max_gap_s` are dropped
/// (droppedFrames()), the others are frames 0, 1, … in rgb.txt's order. base_link is the
/// camera's body frame (REP 103 axes at the optical centre: x along the optical axis), so
/// T_base_camera = cameraMount(0, 0, 0, 0), a pure rotation. Images are read as 8-bit grey and,
/// with non-zero coefficients, undistorted to info().camera (Undistorter). Each frame's depth is
/// the depth image nearest in time within 0.02 s (all zero when none), remapped the same way
/// (nearest neighbour). info().fps is the mean frame rate of the kept frames.
class TumReader : public FrameSource
{
public:
  TumReader(const std::string& dir, double max_gap_s = 0.05);
  cv::Mat image(int k) const override;
  cv::Mat depth(int k) const override;
  /// Images of rgb.txt without ground truth (outside its span or in a gap).
  int droppedFrames() const { return dropped_; }
  const Undistorter& undistorter() const { return undistort_; }

private:
  std::string dir_;
  std::vector<std::string> images_;  // per frame
  std::vector<std::string> depths_;  // per frame, empty: no depth image near in time
  Undistorter undistort_;
  int dropped_ = 0;
};

/// Reads a KITTI odometry sequence folder (dataset/sequences/SS):
///
/// ```
/// DIR/image_0/NNNNNN.png  8-bit grey, rectified images of the left grey camera (camera 0)
/// DIR/calib.txt           line "P0: 12 numbers": camera 0's 3×4 projection matrix, row-major
///                         (fx = P[0], cx = P[2], fy = P[5], cy = P[6]); no distortion
/// DIR/times.txt           one stamp per line (seconds from the sequence's start)
/// DIR/poses.txt or DIR/../../poses/SS.txt (KITTI's dataset/poses/SS.txt, SS the folder's
///                         name): one line of 12 numbers per image, camera 0's 3×4 row-major
///                         camera-to-world pose (optical frame; world = camera 0 at frame 0)
/// ```
///
/// base_link is the camera's body frame, T_base_camera = cameraMount(0, 0, 0, 0) as for
/// SevenScenesReader. The image size is that of image_0/000000.png; info().fps is the mean rate.
class KittiReader : public FrameSource
{
public:
  explicit KittiReader(const std::string& dir);
  cv::Mat image(int k) const override;
  /// Throws: KITTI odometry has no depth images.
  cv::Mat depth(int k) const override;

private:
  std::string dir_;
};

/// Reads a EuRoC MAV sequence in the ASL folder format (DIR is the folder holding mav0/, or
/// mav0/ itself):
///
/// ```
/// mav0/cam0/data.csv        "#timestamp [ns],filename" header, then "stamp_ns,NAME.png" lines
/// mav0/cam0/data/NAME.png   8-bit grey images
/// mav0/cam0/sensor.yaml     T_BS {rows: 4, cols: 4, data: [16 numbers]}: camera-to-body pose;
///                           resolution: [w, h]; intrinsics: [fu, fv, cu, cv];
///                           distortion_model: radial-tangential;
///                           distortion_coefficients: [k1, k2, p1, p2]
/// mav0/state_groundtruth_estimate0/data.csv
///                           "stamp_ns, p_RS_R_x, p_RS_R_y, p_RS_R_z, q_RS_w, q_RS_x, q_RS_y,
///                           q_RS_z, …": pose of the body (IMU) frame in the world
/// ```
///
/// sensor.yaml is read by a small parser of just these keys (the files start with
/// "%YAML:1.0", which YAML 1.2 parsers reject). Ground truth is `ground_truth` when given
/// (a name ending in ".csv": the EuRoC state format above; otherwise the TUM format of
/// readTumTrajectory, as body poses), else the first of mav0/state_groundtruth_estimate0/
/// data.csv, DIR/groundtruth.txt and mav0/groundtruth.txt that exists. base_link is the body
/// frame: T_odom_base is the body pose interpolated at each image's stamp as for TumReader
/// (images without ground truth are dropped), and T_base_camera is T_BS. Images are
/// undistorted to info().camera, the pinhole with the same fu, fv, cu, cv (Undistorter).
class EurocReader : public FrameSource
{
public:
  EurocReader(const std::string& dir, const std::string& ground_truth = "", double max_gap_s = 0.05);
  cv::Mat image(int k) const override;
  /// Throws: EuRoC has no depth images.
  cv::Mat depth(int k) const override;
  int droppedFrames() const { return dropped_; }
  const Undistorter& undistorter() const { return undistort_; }

private:
  std::string mav0_;
  std::vector<std::string> images_;  // per frame
  Undistorter undistort_;
  int dropped_ = 0;
};

/// Opens `dir` in format "render", "7scenes", "tum", "kitti" or "euroc" with each reader's
/// defaults (fps is used by 7scenes, the one format without stamps).
std::unique_ptr<FrameSource> openSequence(const std::string& dir, const std::string& format, double fps);

/// Path of frame k's file under `sub` ("images" or "depth").
std::string framePath(const std::string& dir, const std::string& sub, int k);

}  // namespace hfr_egomotion
