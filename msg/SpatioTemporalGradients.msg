# Spatial gradients of one camera frame over an image pyramid, published by GradientNodelet.
# The consumer keeps the previous message (a shared pointer, no copy) and forms the temporal
# gradient and the coarse-to-fine warps against it.
std_msgs/Header header        # the image's header: stamp and optical frame
float64 frame_interval        # seconds since the previous frame; 0 for the first frame and
                              # after a time jump (the consumer restarts from this frame)
uint32 downsample             # factor the camera image was reduced by before level 0 (1 = none)
uint32 source_width           # camera image size
uint32 source_height
float64[4] source_intrinsics  # fx, fy, cx, cy of the camera image (camera_info K)
uint64 receipt_steady_ns      # steady clock (CLOCK_MONOTONIC) when the image reached the process
GradientLevel[] levels        # level 0 = finest
