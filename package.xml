<?xml version="1.0"?>
<package format="2">
  <name>hfr_egomotion</name>
  <version>0.1.0</version>
  <description>
    Egomotion of a robot's camera at camera rate (120 Hz and up), estimated directly from
    spatio-temporal image gradients with learned or analytic basis flows: the twist of
    base_link with a covariance (a model calibrated on a recording), odometry and tf. A ROS-free
    runtime library (Eigen, OpenCV core and imgproc), the GradientNodelet and EgomotionNodelet
    chain (and a bag-camera nodelet for replays), tools to learn and calibrate a basis from a
    recording, a synthetic scene renderer, and evaluation and benchmark tools.
  </description>
  <maintainer email="maintainers@hfr-egomotion.invalid">hfr_egomotion maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>cv_bridge</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>eigen</depend>
  <depend>fastrtps</depend>
  <build_depend>fastddsgen</build_depend>
  <depend>geometry_msgs</depend>
  <depend>image_transport</depend>
  <depend>libopencv-dev</depend>
  <depend>message_filters</depend>
  <depend>nav_msgs</depend>
  <depend>nodelet</depend>
  <depend>pcl_conversions</depend>
  <depend>pcl_ros</depend>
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
