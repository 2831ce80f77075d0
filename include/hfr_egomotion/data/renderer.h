/// @file renderer.h
/// @brief Synthetic scene renderer: analytically ray-cast textured rigid scenes seen from a
/// moving pinhole camera, with exact ground-truth pose, per-frame motion and depth.
///
/// Texture is procedural multi-octave value noise in world coordinates; octaves finer than
/// about two pixels are faded out and each pixel is supersampled, so gradients look like a
/// real camera's. Sensor noise, brightness jitter and 8-bit quantisation are configurable.
/// Everything is deterministic for a given seed.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/geometry.h"
#include "hfr_egomotion/data/sequence_io.h"

namespace hfr_egomotion
{
enum class SceneType
{
  Corridor,  ///< 3 m wide, 30 m long, 2.5 m high: floor, walls, ceiling, end walls
  Room,      ///< 6 × 4 m, 2.5 m high, with boxes
  Street     ///< streets and crossings lined with buildings and parked cars, under a sky
};

enum class TrajectoryType
{
  Pioneer,       ///< ground robot: forward 0.5–1.5 m/s, yaw ≤ ±30°/s, pitch ±2° at 2–5 Hz
  SixDof,        ///< hand-held-like general motion
  PureRotation,  ///< yaw and pitch about base_link's origin, no translation of the base
  PureForward,   ///< straight forward at a varying speed
  Car            ///< the street's car: 5–15 m/s, turns at crossings (≤ 30°/s), suspension
};

namespace street
{
class Route;
}

bool parseScene(const std::string& s, SceneType& out);
bool parseTrajectory(const std::string& s, TrajectoryType& out);
std::string sceneName(SceneType s);
std::string trajectoryName(TrajectoryType t);

/// Renderer parameters (units in the names; defaults: the package's demo sequence).
struct RenderConfig
{
  SceneType scene = SceneType::Corridor;
  TrajectoryType trajectory = TrajectoryType::Pioneer;
  int width = 512;
  int height = 512;
  double hfov_deg = 90.0;
  double fps = 120.0;
  int frames = 480;
  uint64_t seed = 1;
  double noise_sigma_dn = 1.0;      ///< Gaussian sensor noise, 8-bit digital numbers
  double brightness_jitter = 0.0;   ///< std of a per-frame multiplicative gain change
  int supersample = 2;              ///< samples per pixel along each axis
  bool quantize = true;             ///< round to 8 bits (the image is always 8-bit on disk)
  /// Camera mount on base_link (REP 103): forward, left, up (m), pitch down (rad).
  double mount_forward_m = 0.15;
  double mount_left_m = 0.0;
  double mount_up_m = 0.4;
  double mount_pitch_down_rad = 0.0;
  /// Height of base_link's origin for SixDof and PureRotation (ground robots: on the floor).
  double rig_height_m = 0.6;
  /// Boxes added to the scene (odom corners, m; textured like the scene's own boxes), e.g. an
  /// object at a known distance in front of a wall. Not stored in sequence files.
  struct Box
  {
    Eigen::Vector3d lo, hi;
  };
  std::vector<Box> extra_boxes;

  /// The defaults of a scene: the street's are a 1024×320 image, 80° of horizontal field of
  /// view, the camera at 1.0,0,1.6 m, level, and the car's trajectory; the indoor scenes keep
  /// the struct's defaults.
  static RenderConfig forScene(SceneType scene);

  /// Empty when valid, else what is wrong.
  std::string validate() const;
  PinholeCamera camera() const;
  Eigen::Isometry3d baseToCamera() const;
};

/// Pose of base_link in `odom` (= world) over time.
class Trajectory
{
public:
  Trajectory(const RenderConfig& config, double duration_s);
  Eigen::Isometry3d basePose(double t) const;
  /// The street's route (Car only; else null).
  const street::Route* route() const { return route_.get(); }

private:
  struct PlanarState
  {
    double x, y, yaw;
    double pitch = 0.0, roll = 0.0, z = 0.0;  // the car's suspension
  };
  std::shared_ptr<const street::Route> route_;
  TrajectoryType type_;
  SceneType scene_;
  double rig_height_;
  double dt_;
  std::vector<PlanarState> planar_;
  // Sinusoid parameters: amplitude, frequency (Hz), phase (rad).
  struct Sine
  {
    double a, f, p;
    double operator()(double t) const;
    double rate(double t) const;
  };
  std::vector<Sine> pitch_, speed_, yaw_rate_, pos_[3], ang_[3];
};

/// Axis-aligned textured rectangles: a ray-cast scene.
class Scene
{
public:
  /// The street needs the car's route (its buildings line the route's streets).
  Scene(SceneType type, uint64_t seed, const std::vector<RenderConfig::Box>& extra_boxes = {},
        const street::Route* route = nullptr);
  /// Intensity in [0, 1] of the first surface hit by a ray (unit direction), with the
  /// footprint (m) of one pixel there; returns false if nothing is hit. `range` receives the
  /// distance along the ray.
  bool shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double pixel_angle, float& intensity,
             double& range) const;
  /// Intensity of a ray that hits nothing: the street's untextured sky, 0 indoors.
  float sky() const { return sky_; }

private:
  struct Quad
  {
    int axis;       // normal axis
    double pos;     // plane coordinate
    double lo[2];   // bounds on the other two axes (in order axis+1, axis+2)
    double hi[2];
    double albedo;
    uint64_t seed;
  };
  void addRoomInterior(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, uint64_t& s);
  void addBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, uint64_t& s);
  float texture(const Quad& q, double s, double t, double footprint) const;
  /// The street's many quads: a uniform grid over x, y; quads without bounds (the ground) apart.
  void buildGrid();
  bool hitQuad(const Quad& q, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& best, double& s1,
               double& s2) const;
  std::vector<Quad> quads_;
  float sky_ = 0.0f;
  struct Grid
  {
    bool on = false;
    double x0 = 0, y0 = 0, cell = 8.0, z_max = 0;
    int nx = 0, ny = 0;
    std::vector<int> start, items;  // quads of cell (i, j): items[start[j nx + i] .. start[… + 1])
    std::vector<int> unbounded;
  } grid_;
};

/// One rendered frame with its ground truth.
struct RenderedFrame
{
  int index = 0;
  double stamp = 0.0;            ///< seconds from the sequence start
  cv::Mat image;                 ///< CV_8UC1, what a camera delivers
  cv::Mat intensity;             ///< CV_32FC1 in [0, 1]: image/255, or unquantised if !quantize
  cv::Mat depth;                 ///< CV_32FC1, metres along the optical axis (0: no surface)
  Eigen::Isometry3d T_odom_base = Eigen::Isometry3d::Identity();
  Vector6d motion = Vector6d::Zero();  ///< log(T_{k−1}⁻¹ T_k) of base_link; zero for frame 0
};

/// The ground-truth record of a rendered frame, as the sequence folder and bags store it.
SequenceFrame groundTruth(const RenderedFrame& f);

/// Renders the frames of one sequence.
class SequenceRenderer
{
public:
  /// Throws std::invalid_argument on an invalid config.
  explicit SequenceRenderer(const RenderConfig& config);
  const RenderConfig& config() const { return config_; }
  const PinholeCamera& camera() const { return camera_; }
  const Eigen::Isometry3d& baseToCamera() const { return T_base_camera_; }
  /// Ground-truth pose of frame k (cheap; no rendering).
  Eigen::Isometry3d basePose(int k) const;
  /// Renders frame k (0 ≤ k < frames); `with_depth` also fills the depth image.
  void render(int k, RenderedFrame& out, bool with_depth = true) const;

private:
  RenderConfig config_;
  PinholeCamera camera_;
  Eigen::Isometry3d T_base_camera_;
  Trajectory trajectory_;
  Scene scene_;
};

}  // namespace hfr_egomotion
