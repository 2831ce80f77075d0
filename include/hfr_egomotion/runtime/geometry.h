/// @file geometry.h
/// @brief Rigid-body helpers: SE(3) exponential and logarithm, adjoint, twist conventions.
///
/// A twist is a 6-vector (v_x, v_y, v_z, ω_x, ω_y, ω_z): translation first, then rotation, as in
/// geometry_msgs/Twist. The per-frame motion of doc/design.md is the body twist
/// `log(T_{k-1}⁻¹ T_k)` (metres and radians per frame); velocity is that divided by Δt.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hfr_egomotion
{
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Skew-symmetric matrix of a 3-vector: skew(a) b = a × b.
Eigen::Matrix3d skew(const Eigen::Vector3d& a);

/// SO(3) exponential (Rodrigues).
Eigen::Matrix3d expSO3(const Eigen::Vector3d& w);

/// SO(3) logarithm: rotation vector of R (angle in [0, π]).
Eigen::Vector3d logSO3(const Eigen::Matrix3d& R);

/// SE(3) exponential of a twist (v, ω).
Eigen::Isometry3d expSE3(const Vector6d& xi);

/// SE(3) logarithm: the twist (v, ω) with expSE3(xi) == T.
Vector6d logSE3(const Eigen::Isometry3d& T);

/// Adjoint of T = (R, p): maps a body twist of frame B to frame A where T = T_A_B,
/// Ad_T (v, ω) = (R v + p × R ω, R ω).
Matrix6d adjoint(const Eigen::Isometry3d& T);

/// Per-frame ground-truth motion of doc/design.md: log(T_prev⁻¹ T_cur), the body twist over the
/// frame interval.
Vector6d relativeMotion(const Eigen::Isometry3d& T_prev, const Eigen::Isometry3d& T_cur);

/// Rotation from the REP 103 body convention (x forward, y left, z up) to the optical frame
/// (x right, y down, z forward): the rotation part of T_body_optical for a camera looking
/// along body x.
Eigen::Matrix3d bodyToOpticalRotation();

/// Camera pose on base_link: mounted at (forward, left, up) metres, pitched down by
/// `pitch_down` radians, looking along base x. Returns T_base_camera (optical frame).
Eigen::Isometry3d cameraMount(double forward, double left, double up, double pitch_down);

}  // namespace hfr_egomotion
