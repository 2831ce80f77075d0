/// @file basis_flow.h
/// @brief Basis flow field: K basis flows on a coarse grid, sampled bilinearly per pixel.
///
/// Flow at pixel i is `u_i = W_i y` with `y` the per-frame motion of base_link restricted to
/// the field's degrees of freedom (REP 103). W is stored at (cols × rows) grid nodes spanning
/// the image from pixel 0 to pixel width−1 (height−1); units are pixels per metre
/// (translation) and per radian (rotation) of per-frame motion, in full-resolution pixels.
#pragma once

#include <algorithm>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <opencv2/core.hpp>

#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/geometry.h"

namespace hfr_egomotion
{
/// Vector and matrix over the estimated DOF (K ≤ 6) with inline storage: the per-frame
/// computation allocates nothing on the heap.
using VectorK = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
using MatrixK = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;

/// Degrees of freedom of base_link's per-frame motion, in twist order.
enum class Dof
{
  Vx = 0,
  Vy = 1,
  Vz = 2,
  Wx = 3,
  Wy = 4,
  Wz = 5
};

/// "vx", "vy", "vz", "wx", "wy", "wz".
std::string dofName(Dof d);
/// Inverse of dofName; throws std::invalid_argument on an unknown name.
Dof dofFromName(const std::string& name);
/// True for the translational DOF.
bool isTranslation(Dof d);
/// The Pioneer set of doc/design.md (forward velocity, pitch, yaw), a wheeled ground vehicle's
/// (ground_vehicle: all but the sideways slip vy, which is zero where base_link sits on a car's
/// rear axle or a differential drive's wheel axis; the suspension's bounce, roll and pitch stay)
/// and all six.
std::vector<Dof> pioneerDofs();
std::vector<Dof> groundVehicleDofs();
std::vector<Dof> allDofs();
/// Parses "pioneer", "ground_vehicle", "6dof" or a comma list such as "vx,wy,wz".
std::vector<Dof> parseDofs(const std::string& spec);
/// The 6-DOF twist (v, ω) of a motion y over `dofs`, zero in the DOF not estimated.
Vector6d embedDofs(const VectorK& y, const std::vector<Dof>& dofs);
/// Camera motion T_prev_cur (optical frame) of a base_link motion y over `dofs` (the per-frame
/// body twist of doc/design.md), for a camera mounted at T_base_camera.
Eigen::Isometry3d cameraMotion(const VectorK& y, const std::vector<Dof>& dofs, const Eigen::Isometry3d& T_base_camera);

/// Error thrown when a basis file cannot be read; the message says what is wrong.
class BasisFileError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// Consistency model for the published covariance (doc/design.md): the estimate's covariance is
///   Σ = S^{1/2} (H + Λ0)⁻¹ S^{1/2} + diag_i( Σ_j motion_coeff(i, j) · y_j² + floor(i) ),
/// S = diag(hessian_scale). hessian_scale accounts for the correlation of neighbouring pixels'
/// residuals; motion_coeff models basis error, which grows with the motion it multiplies.
struct CovarianceModel
{
  Eigen::VectorXd hessian_scale;  ///< K, dimensionless
  Eigen::MatrixXd motion_coeff;   ///< K×K, (relative error)² of DOF i per unit y_j²
  Eigen::VectorXd floor;          ///< K, variance floor per DOF (per-frame units²)
  std::string source;             ///< "default" or what it was calibrated on

  /// Uncalibrated starting values for K DOF (documented in the README).
  static CovarianceModel defaults(int k);
  /// Covariance of an estimate `y` whose information matrix (with prior) is `info`.
  MatrixK covariance(const MatrixK& info, const VectorK& y) const;
};

/// K basis flows on a coarse grid.
class BasisFlowField
{
public:
  BasisFlowField() = default;
  /// Zero field; nodes are filled by the caller through node().
  BasisFlowField(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera,
                 std::vector<Dof> dofs, int grid_cols, int grid_rows);

  int imageWidth() const { return camera_.width; }
  int imageHeight() const { return camera_.height; }
  int gridCols() const { return cols_; }
  int gridRows() const { return rows_; }
  int numDofs() const { return static_cast<int>(dofs_.size()); }
  const std::vector<Dof>& dofs() const { return dofs_; }
  const PinholeCamera& camera() const { return camera_; }
  const Eigen::Isometry3d& baseToCamera() const { return T_base_camera_; }
  /// Pixel coordinate of node column i / row j.
  double nodeX(int i) const { return i * step_x_; }
  double nodeY(int j) const { return j * step_y_; }

  /// 2×K flow at node (i, j): row 0 = u, row 1 = v.
  Eigen::Map<Eigen::Matrix<float, 2, Eigen::Dynamic>> node(int i, int j);
  Eigen::Map<const Eigen::Matrix<float, 2, Eigen::Dynamic>> node(int i, int j) const;
  /// Raw storage: rows·cols nodes, row-major, each 2K floats (u_0, v_0, u_1, v_1, …).
  const std::vector<float>& data() const { return data_; }

  /// Bilinear sample at full-resolution pixel (x, y), clamped to the grid; out holds 2K
  /// floats (u_0, v_0, u_1, v_1, …).
  void sample(double x, double y, float* out) const;

  /// Dense flow per unit motion at pyramid level `level`: h·w pixels (row-major) of 2K
  /// floats laid out as sample() does, in that level's pixels.
  void sampleLevel(int level, std::vector<float>& out, int& w, int& h) const;

  /// Flow of motion y at pixel (x, y) (full resolution).
  Eigen::Vector2d flow(double x, double y, const Eigen::VectorXd& motion) const;

  std::string provenance;        ///< how this field was made
  CovarianceModel covariance_model;

  /// Basis uncertainty per node: relative variance of the translational flow (the spread of
  /// the scene's inverse depth there over the training frames divided by its mean squared).
  /// Empty when unknown (analytic scenes). The estimator adds rel_var·|u_translation|² to Σu.
  std::vector<float> translation_rel_var;
  /// Bilinear sample of translation_rel_var at full-resolution pixel (x, y); 0 when empty.
  float sampleRelVar(double x, double y) const;

  /// Analytic field: rotational and translational flows of each DOF through the adjoint of
  /// T_base_camera, with `inverse_depth(x, y)` the assumed scene (1/Z at that pixel).
  static BasisFlowField analytic(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera,
                                 const std::vector<Dof>& dofs, int grid_cols, int grid_rows,
                                 const std::function<double(double, double)>& inverse_depth,
                                 const std::string& provenance);

  /// The same field for images downsampled by `factor` (pixel centres of the small image at
  /// (i + 0.5)·factor − 0.5): intrinsics scaled, flows resampled and divided by factor.
  BasisFlowField resampled(int factor) const;

  /// Writes the self-describing JSON file (OpenCV FileStorage, readable by Python's json).
  void save(const std::string& path) const;
  /// Reads a file written by save(); throws BasisFileError with a clear message.
  static BasisFlowField load(const std::string& path);

  /// Exact equality of every stored field (for round-trip tests).
  bool operator==(const BasisFlowField& o) const;

private:
  /// The grid cell holding pixel (x, y), clamped to the grid: its first node (row-major index)
  /// and the bilinear weights of its four nodes.
  struct Cell
  {
    size_t node;
    float w00, w10, w01, w11;
  };
  Cell cell(double x, double y) const;

  PinholeCamera camera_;
  Eigen::Isometry3d T_base_camera_ = Eigen::Isometry3d::Identity();
  std::vector<Dof> dofs_;
  int cols_ = 0;
  int rows_ = 0;
  double step_x_ = 1.0;
  double step_y_ = 1.0;
  std::vector<float> data_;
};

/// Where full-resolution coordinate `p` falls along a grid axis of `nodes` nodes spaced `step`
/// pixels, clamped to the grid as BasisFlowField::sample does: `g` the grid coordinate, `cell`
/// the first node of its cell (at most nodes − 2) and `frac` = g − cell.
struct GridCoordinate
{
  double g;
  int cell;
  double frac;
};
inline GridCoordinate gridCoordinate(double p, double step, int nodes)
{
  const double g = std::clamp(p / step, 0.0, nodes - 1.0);
  const int cell = std::min(static_cast<int>(g), nodes - 2);
  return GridCoordinate{ g, cell, g - cell };
}

/// A flow field given at a grid's nodes (bilinear between them, constant past the last ones,
/// as BasisFlowField::sample), and the displacement over one frame of the point that follows
/// it. The basis's flow W(x) y is the velocity of the image point at x; over a frame with large
/// motion the point moves through pixels of another flow (a wheel's ground row 20 % nearer at
/// the end of a frame at 12 m/s and 10 Hz; a yaw of 3° a frame turning the rows at the image's
/// sides), so the frame's displacement is the field integrated along the point's path (midpoint
/// steps), not W(x) y at its start. It is exact for a constant twist over a static scene whose
/// inverse depth in the camera's frame the motion leaves unchanged (the ground under a
/// vehicle's motion along it, rotation's flow for any scene) and first order in the change of
/// depth otherwise.
struct NodeFlowField
{
  const float* uv = nullptr;  ///< per node (row-major) u, v at `stride` floats apart
  size_t stride = 2;
  int cols = 0, rows = 0;
  double step_x = 1.0, step_y = 1.0;  ///< node spacing, full-resolution pixels
  double scale = 1.0;                 ///< full-resolution pixels per unit of uv

  /// The field at (x, y), full-resolution pixels.
  void at(double x, double y, double& u, double& v) const
  {
    const GridCoordinate gx = gridCoordinate(x, step_x, cols), gy = gridCoordinate(y, step_y, rows);
    const float* p00 = uv + (static_cast<size_t>(gy.cell) * cols + gx.cell) * stride;
    const float* p10 = p00 + stride;
    const float* p01 = p00 + static_cast<size_t>(cols) * stride;
    const float* p11 = p01 + stride;
    const double a = gx.frac, b = gy.frac;
    const double w00 = (1 - a) * (1 - b), w10 = a * (1 - b), w01 = (1 - a) * b, w11 = a * b;
    u = scale * (w00 * p00[0] + w10 * p10[0] + w01 * p01[0] + w11 * p11[0]);
    v = scale * (w00 * p00[1] + w10 * p10[1] + w01 * p01[1] + w11 * p11[1]);
  }

  /// The displacement over one frame of the point starting at (x, y), full-resolution pixels,
  /// in `steps` midpoint steps (0: the field at the start, the linear model).
  void displacement(double x, double y, int steps, double& dx, double& dy) const
  {
    if (steps <= 0)
    {
      at(x, y, dx, dy);
      return;
    }
    const double h = 1.0 / steps;
    double px = x, py = y;
    for (int q = 0; q < steps; ++q)
    {
      double u1, v1, u2, v2;
      at(px, py, u1, v1);
      at(px + 0.5 * h * u1, py + 0.5 * h * v1, u2, v2);
      px += h * u2;
      py += h * v2;
    }
    dx = px - x;
    dy = py - y;
  }
};

/// Inverse depth of a constant-depth scene.
std::function<double(double, double)> constantInverseDepth(double depth_m);

/// Inverse depth of a flat floor seen by a camera mounted on base_link (base origin on the
/// floor); rays above the horizon or beyond `max_range_m` use 1/max_range_m.
std::function<double(double, double)> groundPlaneInverseDepth(const PinholeCamera& camera,
                                                              const Eigen::Isometry3d& T_base_camera,
                                                              double max_range_m);

}  // namespace hfr_egomotion

namespace hfr_egomotion
{
/// Mean inverse depth per grid node over many depth images (each pixel counts for its nearest
/// node): the assumed scene of a translational basis averaged over a training sequence.
class InverseDepthGrid
{
public:
  InverseDepthGrid(int grid_cols, int grid_rows, int width, int height);
  /// Adds one depth image (CV_32F metres, 0 or non-finite = no measurement).
  void add(const cv::Mat& depth_m);
  int frames() const { return frames_; }
  /// Inverse depth at the node nearest to pixel (x, y); nodes never seen get the mean of all.
  std::function<double(double, double)> field() const;
  /// Per node (row-major), variance of the inverse depth over its mean squared.
  std::vector<float> relativeVariance() const;

private:
  int cols_, rows_, width_, height_;
  int frames_ = 0;
  std::vector<double> sum_;
  std::vector<double> sum2_;
  std::vector<double> count_;
};
}  // namespace hfr_egomotion
