/// @file camera.h
/// @brief Pinhole intrinsics and the per-pixel flow model of a moving camera.
#pragma once

#include <Eigen/Core>

namespace hfr_egomotion
{
/// Pinhole camera (no distortion) in pixel units, optical frame x right, y down, z forward.
struct PinholeCamera
{
  int width = 0;
  int height = 0;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;

  /// Camera with a horizontal field of view (degrees) and the principal point at the centre.
  static PinholeCamera fromFov(int width, int height, double hfov_deg);

  /// Intrinsics of pyramid level `level` (each level halves the size; pixel centres of level
  /// l sit at (i + 0.5)·2^l − 0.5 in full-resolution pixels).
  PinholeCamera atLevel(int level) const;

  /// True when sizes and focal lengths are positive and finite.
  bool valid() const;
};

/// Jacobian of the pixel flow with respect to the camera's own per-frame twist (v, ω) in the
/// optical frame, for a static point seen at pixel (x, y) with inverse depth `rho` (1/Z).
/// Returns the 2×6 matrix A with flow = A · (v, ω) (pixels per metre / radian).
Eigen::Matrix<double, 2, 6> flowJacobian(const PinholeCamera& cam, double x, double y, double rho);

}  // namespace hfr_egomotion
