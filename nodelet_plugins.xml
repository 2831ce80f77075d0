<class_libraries>
<library path="lib/libhfr_egomotion_nodelets">
  <class name="hfr_egomotion/GradientNodelet" type="hfr_egomotion::GradientNodelet" base_class_type="nodelet::Nodelet">
    <description>Camera image (image_raw + camera_info) to spatio-temporal gradients over an image pyramid.</description>
  </class>
  <class name="hfr_egomotion/EgomotionNodelet" type="hfr_egomotion::EgomotionNodelet" base_class_type="nodelet::Nodelet">
    <description>Spatio-temporal gradients to egomotion: twist, odometry, tf and path of base_link.</description>
  </class>
</library>
<library path="lib/libhfr_egomotion_depth_nodelets">
  <class name="hfr_egomotion/TranslationalFlowNodelet" type="hfr_egomotion::TranslationalFlowNodelet" base_class_type="nodelet::Nodelet">
    <description>Gradients and the egomotion's camera motion to the translational flow against a reference frame (dense flow minus rotational flow).</description>
  </class>
  <class name="hfr_egomotion/DepthMapNodelet" type="hfr_egomotion::DepthMapNodelet" base_class_type="nodelet::Nodelet">
    <description>Translational flow to a per-pixel inverse-depth Kalman map: depth image, variance, camera_info and a PCL cloud.</description>
  </class>
</library>
<library path="lib/libhfr_egomotion_dds_nodelets">
  <class name="hfr_egomotion/DdsBridgeNodelet" type="hfr_egomotion::DdsBridgeNodelet" base_class_type="nodelet::Nodelet">
    <description>The chain's twist, odometry and tf on Fast DDS under ROS 2's topic names and types (loopback-only by default).</description>
  </class>
</library>
<library path="lib/libhfr_egomotion_replay_nodelets">
  <class name="hfr_egomotion/BagCameraNodelet" type="hfr_egomotion::BagCameraNodelet" base_class_type="nodelet::Nodelet">
    <description>A camera from a bag inside the manager: its image and camera_info at their recorded spacing, zero-copy to the chain (replays and the demo's CPU figure).</description>
  </class>
</library>
</class_libraries>
