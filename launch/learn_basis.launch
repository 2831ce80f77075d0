<!-- Learns a basis flow file from a recorded bag: images, camera_info and a pose source
     (nav_msgs/Odometry such as wheel odometry, or tf odom -> base_link). The camera's mounting
     comes from the bag's /tf_static (base_link -> the images' frame) or camera_mount.
     Writes OUT, OUT.png (a picture of each basis flow) and OUT.report.txt, then exits.
       roslaunch hfr_egomotion learn_basis.launch bag:=/path/drive.bag out:=/path/basis.json -->
<launch>
  <arg name="bag" doc="the recording"/>
  <arg name="out" doc="basis file to write"/>
  <arg name="dof" default="pioneer" doc="pioneer (vx, wy, wz), 6dof, or a list such as vx,wz"/>
  <arg name="image_topic" default="/camera/image_raw"/>
  <arg name="info_topic" default="/camera/camera_info"/>
  <arg name="odom_topic" default="/odom" doc="nav_msgs/Odometry, or tf"/>
  <arg name="method" default="flow" doc="flow (dense optical flow), gradients or combined (the mean of both)"/>
  <arg name="step" default="1" doc="learn from frame pairs this many frames apart"/>
  <arg name="time_offset" default="0.0" doc="pose time minus image time, s"/>
  <arg name="extra" default="" doc="further options of learn_basis, e.g. --camera-mount 0.15,0,0.4,0"/>
  <node pkg="hfr_egomotion" type="learn_basis" name="learn_basis" output="screen" required="true"
        args="$(arg bag) --out $(arg out) --dof $(arg dof) --image-topic $(arg image_topic)
              --info-topic $(arg info_topic) --odom-topic $(arg odom_topic) --method $(arg method)
              --step $(arg step) --time-offset $(arg time_offset) $(arg extra)"/>
</launch>
