%YAML:1.0
# The shipped depth configuration: the one scripts/demo, the tests and the CPU figure use.
# DIS FAST on the gradient message's level 1 (256x256 for a 512x512 camera) at finest scale 1
# (patches every 4 px, no variational refinement), each pixel's flow then refined along the
# motion's epipolar lines (epipolar_iterations: per 8x8 patch every 4 px, one inverse depth by
# Gauss-Newton on the brightness, the reference sampled bicubically at the last step), updated
# at most 10 times a second (max_update_rate), and then once the median translational flow is
# predicted to reach 1.2 px, at the latest every 12
# frames (120 Hz corridor: every 12th frame; 30 Hz room: every 3rd). Each update first corrects
# the motion's rotation from the dense flow itself (the flow onto its epipolar lines), then fits
# it on the brightness with the inverse depths of patches every 16 px
# (epipolar_rotation_iterations). The choice and the alternatives measured (measurement: direct
# among them): doc/depth.md. Every parameter: doc/ros_api.md.
# [0, 6]: pyramid level of the gradient message the depth map is computed at (it must carry its blurred image and gradients); depth/camera_info is scaled to it
level: 1
# one of flow, direct: how a pixel's inverse depth is measured: flow (dense flow minus the rotational flow, TranslationalFlowNodelet) or direct (its brightness searched along its epipolar line in the reference frame, from its predicted depth; DepthMapNodelet reads the gradients itself)
measurement: "flow"
# one of dis, tvl1: dense flow: dis (OpenCV DIS, real time) or tvl1 (TV-L1, about a second a frame: offline)
flow_method: "dis"
# one of ultrafast, fast, medium: DIS preset (speed against accuracy)
dis_preset: "fast"
# [-1, 6]: DIS finest scale (0: flow at every pixel of the level; -1: the preset's)
dis_finest_scale: 1
# px; [-1, 64]: DIS patch stride (-1: the preset's)
dis_patch_stride: 4
# [-1, 100]: DIS variational refinement iterations (-1: the preset's)
dis_refinement_iterations: 0
# 1/px; [0, inf]: image gradient along the epipolar line (intensity in [0, 1] per level pixel) below which a pixel has no texture to measure
min_gradient: 0.002
# frames; [1, 60]: frames between the reference frame and the current one (the most, with target_parallax_px): the map is updated against the frame that many estimates back
reference_gap: 12
# px; [0, inf]: update as soon as the median translational flow is predicted to reach this (from the last update's flow per metre of translation), at the latest every reference_gap frames; 0: every reference_gap frames
target_parallax_px: 1.2
# Hz; [0, inf]: the map is updated at most this often (the next update waits until 1/max_update_rate has passed since the reference frame, whatever reference_gap and target_parallax_px say): it bounds the CPU the depth stages take at any speed and frame rate; 0: no bound
max_update_rate: 10
# deg; [0, 10]: each update first corrects the motion's rotation from the dense flow (the correction that brings the flow onto its epipolar lines), up to this angle; 0: no correction (the 30 Hz 7-Scenes files: there it made the map worse)
max_rotation_correction_deg: 1
# [0, 20]: each update refines the dense flow along the motion's epipolar lines: a patch of epipolar_patch_size pixels every epipolar_patch_stride takes one inverse depth, this many Gauss-Newton steps on the brightness from the flow's; each pixel's flow then lies on its line (0: the dense flow as it is)
epipolar_iterations: 2
# [0, 20]: before the epipolar refinement, this many Gauss-Newton steps of the motion's rotation jointly with the inverse depths of patches every 2 epipolar_patch_size pixels, on the brightness (the patches' unknowns eliminated); the map is updated with that rotation, within max_rotation_correction_deg of the motion's (0: none)
epipolar_rotation_iterations: 2
# px; (0, inf]: std of one component of the dense flow (level pixels)
flow_sigma_px: 0.07
# px/px; [0, inf]: the dense flow's std that grows with the translational flow, per px of it: a pixel's flow std is sqrt(flow_sigma_px^2 + (flow_sigma_rel |flow|)^2)
flow_sigma_rel: 0.05
