/// @file conversions.h
/// @brief Eigen poses to geometry_msgs (the ROS layer's conversions, shared by the nodelets and
/// the bag-writing tools).
#pragma once

#include <Eigen/Geometry>
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>

namespace hfr_egomotion
{
/// The transform of pose T (translation and unit quaternion).
inline geometry_msgs::Transform toTransform(const Eigen::Isometry3d& T)
{
  geometry_msgs::Transform t;
  const Eigen::Quaterniond q(T.linear());
  t.translation.x = T.translation().x();
  t.translation.y = T.translation().y();
  t.translation.z = T.translation().z();
  t.rotation.x = q.x();
  t.rotation.y = q.y();
  t.rotation.z = q.z();
  t.rotation.w = q.w();
  return t;
}

/// The pose of T (position and unit quaternion).
inline geometry_msgs::Pose toPose(const Eigen::Isometry3d& T)
{
  const geometry_msgs::Transform t = toTransform(T);
  geometry_msgs::Pose p;
  p.position.x = t.translation.x;
  p.position.y = t.translation.y;
  p.position.z = t.translation.z;
  p.orientation = t.rotation;
  return p;
}
}  // namespace hfr_egomotion
