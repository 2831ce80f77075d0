%YAML:1.0
# The depth stages for a 30 Hz hand-held camera with real images (7-Scenes): a fixed reference
# 3 frames back (frame-to-frame poses are not accurate enough for consecutive pairs) and a
# flow noise of 0.3 px (JPEG images, motion blur). Figures: doc/depth.md. Every parameter:
# doc/ros_api.md.
# [0, 6]: pyramid level of the gradient message the depth map is computed at (it must carry its blurred image and gradients); depth/camera_info is scaled to it
level: 1
# one of dis, tvl1: dense flow: dis (OpenCV DIS, real time) or tvl1 (TV-L1, about a second a frame: offline)
flow_method: "dis"
# one of ultrafast, fast, medium: DIS preset (speed against accuracy)
dis_preset: "fast"
# [-1, 6]: DIS finest scale (0: flow at every pixel of the level; -1: the preset's)
dis_finest_scale: 1
# 1/px; [0, inf]: image gradient along the epipolar line (intensity in [0, 1] per level pixel) below which a pixel has no texture to measure
min_gradient: 0.002
# frames; [1, 60]: frames between the reference frame and the current one (the most, with target_parallax_px): the map is updated against the frame that many estimates back
reference_gap: 3
# px; [0, inf]: update as soon as the median translational flow is predicted to reach this (from the last update's flow per metre of translation), at the latest every reference_gap frames; 0: every reference_gap frames
target_parallax_px: 0.0
# px; (0, inf]: std of one component of the dense flow (level pixels)
flow_sigma_px: 0.3
