%YAML:1.0
# config/depth_30hz.yaml with the direct measurement (no dense flow) for a real 30 Hz hand-held
# camera: each pixel's brightness matched along its epipolar line. direct_sigma_intensity 0.01
# was chosen on 7-Scenes RedKitchen frames 400-499, which the figures of doc/depth.md (frames
# 0-399) do not use.
# [0, 6]: pyramid level of the gradient message the depth map is computed at (it must carry its blurred image and gradients); depth/camera_info is scaled to it
level: 1
# one of flow, direct: how a pixel's inverse depth is measured: flow (dense flow minus the rotational flow, TranslationalFlowNodelet) or direct (its brightness searched along its epipolar line in the reference frame, from its predicted depth; DepthMapNodelet reads the gradients itself)
measurement: "direct"
# 1/px; [0, inf]: image gradient along the epipolar line (intensity in [0, 1] per level pixel) below which a pixel has no texture to measure
min_gradient: 0.002
# frames; [1, 60]: frames between the reference frame and the current one (the most, with target_parallax_px): the map is updated against the frame that many estimates back
reference_gap: 3
# px; [0, inf]: update as soon as the median translational flow is predicted to reach this (from the last update's flow per metre of translation), at the latest every reference_gap frames; 0: every reference_gap frames
target_parallax_px: 0.0
# (0, inf]: direct: std of one blurred intensity (in [0, 1]) of either frame; sets each measurement's variance with the image gradient along the epipolar line
direct_sigma_intensity: 0.01
