<?xml version="1.0"?>
<package format="2">
  <name>hfr_egomotion</name>
  <version>0.1.0</version>
  <description>
    Egomotion at camera rate (120 Hz and up) directly from spatio-temporal image gradients with
    learned basis flows, and dense depth from that motion. ROS-free core library, nodelets,
    a synthetic scene renderer and evaluation tools.
  </description>
  <maintainer email="maintainers@hfr-egomotion.invalid">hfr_egomotion maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>cv_bridge</depend>
  <depend>diagnostic_updater</depend>
  <depend>eigen</depend>
  <depend>geometry_msgs</depend>
  <depend>image_transport</depend>
  <depend>libopencv-dev</depend>
  <depend>nav_msgs</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>rosbag</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>tf2_msgs</depend>
  <depend>tf2_ros</depend>

  <test_depend>gtest</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
