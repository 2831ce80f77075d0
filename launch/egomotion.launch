<launch>
  <!-- The egomotion chain for a camera: GradientNodelet and EgomotionNodelet in one nodelet
       manager (zero-copy). rectify:=true undistorts inside GradientNodelet: Debian's
       ros-image-proc ships its nodelet library without the plugin description, so
       image_proc/rectify cannot be loaded into a manager there. -->
  <arg name="camera" default="camera" doc="namespace of the camera's image_raw and camera_info"/>
  <arg name="image" default="image_raw" doc="image topic in that namespace"/>
  <arg name="manager" default="" doc="an existing nodelet manager to load into (e.g. the camera driver's); empty: start one"/>
  <arg name="rectify" default="false" doc="undistort with camera_info's D, R, P before the gradients (distorted lenses)"/>
  <arg name="config" default="$(find hfr_egomotion)/config/6dof.yaml" doc="parameter set: config/6dof.yaml, config/pioneer.yaml (120 Hz sets), config/6dof_30hz.yaml (a 30 Hz hand-held camera) or config/car_30hz.yaml (a car outdoors)"/>
  <arg name="basis_file" default="" doc="basis flow file; empty: analytic bases from the parameters"/>
  <arg name="depth" default="false" doc="also run the depth stages (TranslationalFlowNodelet, DepthMapNodelet): depth/image, depth/points"/>
  <arg name="depth_measurement" default="flow" doc="flow (dense flow: TranslationalFlowNodelet, then DepthMapNodelet) or direct (DepthMapNodelet alone, from the gradients); overrides the file's"/>
  <arg name="depth_config" default="$(eval find('hfr_egomotion') + ('/config/depth_direct.yaml' if depth_measurement == 'direct' else '/config/depth.yaml'))" doc="the depth stages' parameter file (default: config/depth.yaml; with depth_measurement:=direct, config/depth_direct.yaml)"/>
  <arg name="dds" default="false" doc="also bridge the twist, odometry and tf to Fast DDS under ROS 2's names (DdsBridgeNodelet; loopback only)"/>
  <arg name="dds_domain" default="0" doc="the DDS domain of the bridge (ROS 2's ROS_DOMAIN_ID)"/>
  <arg name="rviz" default="false" doc="open rviz/egomotion.rviz"/>
  <arg name="debug_pointers" default="false" doc="test only: publish message addresses on debug/*"/>
  <arg name="standalone" default="false" doc="run the same classes as two separate nodes instead of nodelets"/>

  <arg name="own_manager" value="$(eval manager == '')"/>
  <arg name="mgr" value="$(eval 'hfr_egomotion_manager' if manager == '' else manager)"/>
  <arg name="image_topic" value="$(arg camera)/$(arg image)"/>

  <node if="$(eval own_manager and not standalone)" pkg="nodelet" type="nodelet"
        name="hfr_egomotion_manager" args="manager" output="screen"
        launch-prefix="$(optenv HFR_MANAGER_PREFIX)"/>

  <rosparam command="load" file="$(arg config)"/>
  <group unless="$(arg standalone)">
    <node pkg="nodelet" type="nodelet" name="gradients" args="load hfr_egomotion/GradientNodelet $(arg mgr)" output="screen">
      <remap from="image_raw" to="$(arg image_topic)"/>
      <param name="rectify" value="$(arg rectify)"/>
      <param name="debug_pointers" value="$(arg debug_pointers)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="egomotion" args="load hfr_egomotion/EgomotionNodelet $(arg mgr)" output="screen">
      <param name="basis_file" value="$(arg basis_file)"/>
      <param name="debug_pointers" value="$(arg debug_pointers)"/>
    </node>
  </group>
  <group if="$(eval depth and not standalone)">
    <node if="$(eval depth_measurement == 'flow')" pkg="nodelet" type="nodelet" name="translational_flow" args="load hfr_egomotion/TranslationalFlowNodelet $(arg mgr)" output="screen">
      <param name="depth_config" value="$(arg depth_config)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="depth" args="load hfr_egomotion/DepthMapNodelet $(arg mgr)" output="screen">
      <param name="depth_config" value="$(arg depth_config)"/>
      <param name="measurement" value="$(arg depth_measurement)"/>
    </node>
  </group>
  <node if="$(eval dds and not standalone)" pkg="nodelet" type="nodelet" name="dds_bridge" args="load hfr_egomotion/DdsBridgeNodelet $(arg mgr)" output="screen">
    <param name="domain_id" value="$(arg dds_domain)"/>
  </node>
  <node if="$(eval dds and standalone)" pkg="hfr_egomotion" type="dds_bridge_node" name="dds_bridge" output="screen">
    <param name="domain_id" value="$(arg dds_domain)"/>
  </node>
  <group if="$(arg standalone)">
    <node pkg="hfr_egomotion" type="gradient_node" name="gradients" output="screen">
      <remap from="image_raw" to="$(arg image_topic)"/>
      <param name="rectify" value="$(arg rectify)"/>
    </node>
    <node pkg="hfr_egomotion" type="egomotion_node" name="egomotion" output="screen">
      <param name="basis_file" value="$(arg basis_file)"/>
    </node>
    <node if="$(eval depth and depth_measurement == 'flow')" pkg="hfr_egomotion" type="translational_flow_node" name="translational_flow" output="screen">
      <param name="depth_config" value="$(arg depth_config)"/>
    </node>
    <node if="$(arg depth)" pkg="hfr_egomotion" type="depth_map_node" name="depth" output="screen">
      <param name="depth_config" value="$(arg depth_config)"/>
      <param name="measurement" value="$(arg depth_measurement)"/>
    </node>
  </group>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find hfr_egomotion)/rviz/egomotion.rviz"/>
</launch>
