#include "hfr_egomotion/runtime/geometry.h"

#include <cmath>

namespace hfr_egomotion
{
Eigen::Matrix3d skew(const Eigen::Vector3d& a)
{
  Eigen::Matrix3d S;
  S << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return S;
}

Eigen::Matrix3d expSO3(const Eigen::Vector3d& w)
{
  const double theta = w.norm();
  if (theta < 1e-12)
  {
    return Eigen::Matrix3d::Identity() + skew(w);
  }
  return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
}

Eigen::Vector3d logSO3(const Eigen::Matrix3d& R)
{
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

namespace
{
// V(ω) of the SE(3) exponential: t = V v.
Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& w)
{
  const double theta = w.norm();
  const Eigen::Matrix3d W = skew(w);
  if (theta < 1e-6)
  {
    return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  }
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}
}  // namespace

Eigen::Isometry3d expSE3(const Vector6d& xi)
{
  const Eigen::Vector3d v = xi.head<3>();
  const Eigen::Vector3d w = xi.tail<3>();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = expSO3(w);
  T.translation() = leftJacobian(w) * v;
  return T;
}

Vector6d logSE3(const Eigen::Isometry3d& T)
{
  const Eigen::Vector3d w = logSO3(T.linear());
  Vector6d xi;
  xi.head<3>() = leftJacobian(w).inverse() * T.translation();
  xi.tail<3>() = w;
  return xi;
}

Matrix6d adjoint(const Eigen::Isometry3d& T)
{
  const Eigen::Matrix3d R = T.linear();
  Matrix6d A = Matrix6d::Zero();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = skew(T.translation()) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

Vector6d relativeMotion(const Eigen::Isometry3d& T_prev, const Eigen::Isometry3d& T_cur)
{
  return logSE3(T_prev.inverse() * T_cur);
}

Eigen::Matrix3d bodyToOpticalRotation()
{
  // Columns: optical x, y, z expressed in body axes.
  Eigen::Matrix3d R;
  R << 0.0, 0.0, 1.0,  //
      -1.0, 0.0, 0.0,  //
      0.0, -1.0, 0.0;
  return R;
}

Eigen::Isometry3d cameraMount(double forward, double left, double up, double pitch_down)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Pitching down is a positive rotation about body y (REP 103: y left).
  T.linear() = Eigen::AngleAxisd(pitch_down, Eigen::Vector3d::UnitY()).toRotationMatrix() *
               bodyToOpticalRotation();
  T.translation() = Eigen::Vector3d(forward, left, up);
  return T;
}

}  // namespace hfr_egomotion
