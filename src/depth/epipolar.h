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
/// ρ = 0 (0 at the epipole, where ê is zero). Without a branch, so that a row of it vectorises
/// (T = float, translational_flow.cpp).
template <typename T>
struct RayT
{
  T p0x = 0, p0y = 0, ex = 0, ey = 0, rate = 0;
};
using Ray = RayT<double>;

template <typename T>
inline RayT<T> ray(T q0, T q1, T q2, T m0, T m1, T m2)
{
  RayT<T> r;
  const T iz = T(1) / q2;
  r.p0x = q0 * iz;
  r.p0y = q1 * iz;
  const T ex = (m0 - r.p0x * m2) * iz, ey = (m1 - r.p0y * m2) * iz;
  r.rate = std::sqrt(ex * ex + ey * ey);
  const T inv = T(1) / (r.rate + T(1e-30));  // ê = 0 where the rate is 0 (no branch)
  r.ex = ex * inv;
  r.ey = ey * inv;
  return r;
}

inline Ray ray(const Eigen::Vector3d& q, const Eigen::Vector3d& m)
{
  return ray<double>(q.x(), q.y(), q.z(), m.x(), m.y(), m.z());
}
}  // namespace epipolar
}  // namespace hfr_egomotion
