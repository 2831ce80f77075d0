<launch>
  <!-- Plays a bag with simulated time (as users replay recordings with tf) and runs the
       egomotion chain on it. -->
  <arg name="bag" default="" doc="required: absolute path of the bag (e.g. written by render_sequence --bag)"/>
  <arg name="rate" default="1.0" doc="playback rate (1.0 = real time)"/>
  <arg name="camera" default="camera"/>
  <arg name="config" default="$(find hfr_egomotion)/config/6dof.yaml"/>
  <arg name="basis_file" default=""/>
  <arg name="rviz" default="false"/>
  <arg name="depth" default="false" doc="also run the depth stages"/>

  <param name="use_sim_time" value="true"/>
  <include file="$(find hfr_egomotion)/launch/egomotion.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="basis_file" value="$(arg basis_file)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="depth" value="$(arg depth)"/>
  </include>
  <!-- A short delay lets the chain subscribe before the first frame. -->
  <node pkg="rosbag" type="play" name="player" args="--clock -d 2 -r $(arg rate) $(arg bag)" required="true"/>
</launch>
