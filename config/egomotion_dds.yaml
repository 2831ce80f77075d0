%YAML:1.0
# The native DDS front end's parameters (egomotion_dds --params) for the package's rendered
# Pioneer camera: no basis file, so the analytic basis of a constant 2 m scene with the Pioneer's
# DOF, the camera's mount from rt/tf_static (dds_play publishes a bag's). The estimator's keys
# come from an estimator file: egomotion_dds --params config/egomotion_dds.yaml
# --config config/estimator_120hz.yaml. Every key: parameter_table --markdown frontend_file.
# estimated DOF of base_link: pioneer (vx, wy, wz), ground_vehicle (all but vy), 6dof, or a list such as vx,wz
dofs: "pioneer"
# one of constant_depth, ground_plane: scene of the analytic translational basis
translation_model: "constant_depth"
# m; (0, inf): depth of the constant_depth scene
assumed_depth: 2.0
# the robot's frame (REP 105): the twist's frame
base_frame: "base_link"
# the odometry's frame
odom_frame: "odom"
# the camera's topic prefix: rt/<camera>/image_raw and camera_info
camera: "camera"
