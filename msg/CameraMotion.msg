# The egomotion estimate of one frame interval as the camera saw it, published by
# EgomotionNodelet beside the twist for the stages that follow (translational flow, depth):
# stamped like the gradient message of the current frame, so they pair on stamps without a tf
# lookup.
std_msgs/Header header          # the current frame's stamp and optical frame
float64 dt                      # seconds from the previous frame used to this one
geometry_msgs/Transform motion  # T_prev_cur: the current camera's pose in the previous camera's
                                # optical frame (X_prev = T_prev_cur X_cur)
float64[36] covariance          # of the per-frame camera twist log(T_prev_cur) = (v, w), optical
                                # frame, row-major; the DOF of base_link not estimated are held
                                # at zero by the model and add nothing
string[] dofs                   # the estimated DOF of base_link (vx, vy, vz, wx, wy, wz)
bool valid                      # false: texture-less or ill-conditioned (the prior's answer)
