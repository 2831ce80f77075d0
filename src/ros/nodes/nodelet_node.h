// A standalone node running one of the package's nodelets in its own process (the same class
// as in a manager), as image_proc's nodes do.
#pragma once

#include <nodelet/loader.h>
#include <ros/ros.h>

namespace hfr_egomotion
{
inline int runNodeletAsNode(int argc, char** argv, const char* node_name, const char* nodelet_type)
{
  ros::init(argc, argv, node_name);
  nodelet::Loader loader;
  nodelet::M_string remap(ros::names::getRemappings());
  nodelet::V_string nargv;
  if (!loader.load(ros::this_node::getName(), nodelet_type, remap, nargv))
  {
    ROS_FATAL("could not load %s", nodelet_type);
    return 1;
  }
  ros::spin();
  return 0;
}
}  // namespace hfr_egomotion
