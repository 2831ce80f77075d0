%YAML:1.0
# The direct measurement at 120 Hz (egomotion.launch depth:=true depth_measurement:=direct
# loads this file): config/depth.yaml with measurement direct and the schedule it was measured
# with, an update every 4 frames without a bound on the rate. Each pixel's brightness is matched
# along its epipolar line from its predicted depth, over five samples: a longer gap (12 updates
# a second, 2.4 px of flow) moves the image too far for them (the rendered corridor's NEES 36
# against 0.9). No dense flow: DepthMapNodelet reads the gradients.
# Figures: doc/depth.md. Every parameter: doc/ros_api.md.
# [0, 6]: pyramid level of the gradient message the depth map is computed at (it must carry its blurred image and gradients); depth/camera_info is scaled to it
level: 1
# one of flow, direct: how a pixel's inverse depth is measured: flow (dense flow minus the rotational flow, TranslationalFlowNodelet) or direct (its brightness searched along its epipolar line in the reference frame, from its predicted depth; DepthMapNodelet reads the gradients itself)
measurement: "direct"
# one of dis, tvl1: dense flow: dis (OpenCV DIS, real time) or tvl1 (TV-L1, about a second a frame: offline)
flow_method: "dis"
# one of ultrafast, fast, medium: DIS preset (speed against accuracy)
dis_preset: "fast"
# [-1, 6]: DIS finest scale (0: flow at every pixel of the level; -1: the preset's)
dis_finest_scale: 0
# px; [-1, 64]: DIS patch stride (-1: the preset's)
dis_patch_stride: 5
# [-1, 100]: DIS variational refinement iterations (-1: the preset's)
dis_refinement_iterations: 0
# 1/px; [0, inf]: image gradient along the epipolar line (intensity in [0, 1] per level pixel) below which a pixel has no texture to measure
min_gradient: 0.002
# frames; [1, 60]: frames between the reference frame and the current one (the most, with target_parallax_px): the map is updated against the frame that many estimates back
reference_gap: 4
# px; [0, inf]: update as soon as the median translational flow is predicted to reach this (from the last update's flow per metre of translation), at the latest every reference_gap frames; 0: every reference_gap frames
target_parallax_px: 1.2
# Hz; [0, inf]: the map is updated at most this often (the next update waits until 1/max_update_rate has passed since the reference frame, whatever reference_gap and target_parallax_px say): it bounds the CPU the depth stages take at any speed and frame rate; 0: no bound
max_update_rate: 0
# px; (0, inf]: std of one component of the dense flow (level pixels)
flow_sigma_px: 0.08
# px/px; [0, inf]: the dense flow's std that grows with the translational flow, per px of it: a pixel's flow std is sqrt(flow_sigma_px^2 + (flow_sigma_rel |flow|)^2)
flow_sigma_rel: 0.06
