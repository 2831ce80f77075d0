# One pyramid level of a frame: the 3x3-Gaussian-blurred image and its Sobel/8 gradients
# (intensity scaled to [0, 1], per pixel of this level), row-major float32, and the pinhole
# intrinsics of this level (pixel centres at (i + 0.5) * 2^l - 0.5 of level 0). On the levels
# below the gradient nodelet's ~first_gradient_level, blurred, gx and gy are empty (not
# computed); width, height and the intrinsics are still filled.
uint32 width
uint32 height
float64 fx
float64 fy
float64 cx
float64 cy
float32[] blurred
float32[] gx
float32[] gy
