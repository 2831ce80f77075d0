// The epipolar geometry both translational-flow measurements share (translational_flow.cpp,
// direct_measurement.cpp): with q = K R K⁻¹ (u, v, 1) and m = K t (T_ref_cur = (R, t)), the
// reference pixel of current pixel (u, v) at inverse depth ρ is (q + ρ m) / (q₃ + ρ m₃): it
// starts at the rotational position p₀ = q / q₃ (ρ = 0) and moves along dp/dρ = (m − p₀ m₃) / q₃.
#pragma once

#include <cmath>

#include <Eigen/Geometry>

#include "hfr_egomotion/runtime/camera.h"

namespace hfr_egomotion
{
namespace epipolar
{
/// K R K⁻¹ and K t of T_ref_cur in `cam`'s pixels.
inline void setup(const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur, Eigen::Matrix3d& KRKinv,
                  Eigen::Vector3d& m)
{
  Eigen::Matrix3d K;
  K << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1;
  KRKinv = K * T_ref_cur.linear() * K.inverse();
  m = K * T_ref_cur.translation();
}

/// A pixel's rotational position and the unit direction ê of dp/dρ there; `rate` = |dp/dρ| at
/// ρ = 0 (0 at the epipole, where ê is zero).
struct Ray
{
  double p0x = 0.0, p0y = 0.0, ex = 0.0, ey = 0.0, rate = 0.0;
};

inline Ray ray(const Eigen::Vector3d& q, const Eigen::Vector3d& m)
{
  Ray r;
  const double iz = 1.0 / q.z();
  r.p0x = q.x() * iz;
  r.p0y = q.y() * iz;
  const double ex = (m.x() - r.p0x * m.z()) * iz, ey = (m.y() - r.p0y * m.z()) * iz;
  r.rate = std::sqrt(ex * ex + ey * ey);
  if (r.rate > 0.0)
  {
    r.ex = ex / r.rate;
    r.ey = ey / r.rate;
  }
  return r;
}
}  // namespace epipolar
}  // namespace hfr_egomotion
