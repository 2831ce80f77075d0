<launch>
  <!-- Replays a bag written by `render_sequence ... --bag FILE` with simulated time, as users
       replay recordings. rviz:=true shows the camera image and the ground-truth odometry. -->
  <arg name="bag" doc="absolute path of a bag written by render_sequence --bag"/>
  <arg name="rate" default="1.0" doc="playback rate (1.0 = real time)"/>
  <arg name="rviz" default="false" doc="open rviz with rviz/ground_truth.rviz"/>

  <param name="use_sim_time" value="true"/>
  <node pkg="rosbag" type="play" name="player" args="--clock -r $(arg rate) $(arg bag)" required="true"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find hfr_egomotion)/rviz/ground_truth.rviz"/>
</launch>
