%YAML:1.0
# Estimator parameters for a 30 Hz camera (hand-held; the built-in set below 90 Hz, chosen on
# 7-Scenes RedKitchen frames 0-349, doc/accuracy.md). Read by `run_sequence --config`. Units and ranges:

# σ_I: standard deviation of the temporal gradient's noise, intensity scaled to [0, 1].
# Sets the floor of every pixel's weight.
# intensity in [0, 1]; (0, inf): std of the temporal gradient's noise (sigma_I); the floor of every pixel's weight
sigma_intensity: 0.02
# √Σu: flow uncertainty of the basis in full-resolution pixels (isotropic).
# A basis built from training data adds its own per-pixel uncertainty on top.
# px (full resolution); [0, inf): flow uncertainty of the basis (sqrt of Sigma_u), isotropic
sigma_flow_px: 1.0
# Coarse-to-fine schedule "LEVEL:ITERATIONS,..." (level 0 = full resolution, each level halves
# the size). Each iteration warps the current frame by the estimate (bilinear, floating point)
# and solves for the increment. Levels 0..6, iterations 1..50, coarse first.
# coarse-to-fine LEVEL:ITERATIONS,... (level 0: full resolution; levels 0-6, iterations 1-50, coarse first)
schedule: "2:3,1:3"
# Prior on the per-frame motion N(0, diag(σ²)): metres and radians per frame; > 0. The
# translation prior is far below the true motion on purpose: with a constant-depth basis the
# data trade vertical translation against pitch, and the prior keeps the rotation (doc/accuracy.md).
# m per frame; (0, inf): std of the zero-motion prior on per-frame translation
prior_sigma_translation: 0.001
# rad per frame; (0, inf): std of the zero-motion prior on per-frame rotation
prior_sigma_rotation: 0.1
# Pixels ignored at each border of every level; >= 1.
# px per level; [1, 1e+06]: pixels ignored at each border of every level
border_px: 2
# A frame with fewer than this share of textured pixels is flagged (estimate = prior); [0, 1].
# [0, 1]: share of textured pixels below which a frame is flagged
min_textured_fraction: 0.01
# |∇I| counted as textured, intensity per pixel (1/255: one grey level per pixel); > 0.
# intensity per px; [0, inf): |grad I| counted as textured
texture_gradient: 0.00392156862745098
# Condition number of the Jacobi-scaled Hessian above which a frame is flagged; > 1.
# (1, inf): condition number of the scaled Hessian above which a frame is flagged
max_condition: 1.0e+7
# Robust loss on the residual in units of its modelled std: l2, cauchy or tukey, and its
# scale (> 0). Weights apply from a frame's second pass on.
# one of l2, cauchy, tukey: robust loss on the normalised brightness residual
loss: cauchy
# residual std; (0, inf): scale c of the robust loss, in units of the residual's modelled std
loss_scale: 2.385
# Global gain and offset between the two frames (auto-exposure), estimated with the motion and
# marginalised out of the published covariance; 0 or 1. Their prior stds (> 0).
# true or false: estimate a global gain and offset per frame pair (auto-exposure) with the motion
gain_compensation: 1
# (0, inf): prior std of the gain minus 1
prior_sigma_gain: 0.1
# intensity in [0, 1]; (0, inf): prior std of the offset
prior_sigma_offset: 0.05
# Constant-velocity prior: std of the velocity's random walk, m/s and rad/s per √s (>= 0);
# 0 disables it.
# m/s per sqrt(s); [0, inf): constant-velocity prior: random-walk std of the velocity (0: off)
process_noise_translation: 0.0
# rad/s per sqrt(s); [0, inf): constant-velocity prior: random-walk std of the rotation rate (0: off)
process_noise_rotation: 0.0
# Threads over row bands of each pass (1: none; 0: all hardware threads; at most 16). Bands
# are reduced in order: repeatable for a given count.
# [0, 16]: row-band threads of each accumulation pass (0: all cores)
threads: 1
# Normal equations from per-cell moments of the gradients ("moments", exact for the bilinear
# basis and faster, gain compensation included) or the per-pixel sum ("direct").
# one of moments, direct: normal equations from per-cell moments (exact for the bilinear basis) or the direct sum
accumulation: moments
# The basis W per pixel: 0, bilinear between the grid's nodes (13 sums per pixel); B > 0,
# constant over blocks of at most B×B pixels of each level, within one grid cell, at the block's
# centre (5 sums per pixel; as accurate on the demo's training sequence and 7-Scenes frames
# 0-349, doc/accuracy.md). 0..64.
# px; [0, 64]: basis constant over blocks of at most this many pixels square (0: bilinear per pixel)
basis_block_px: 8
# The warp's displacement over a frame: the flow integrated along each point's path (a car's
# frame at 10-30 Hz moves the road's points through rows of other depths); 0: the flow at the
# point's start, which a high-rate camera's small motion per frame leaves exact enough.
# x
# steps; [0, 8]: the warp's displacement over a frame: the basis's flow integrated along each point's path in this many midpoint steps (large motion per frame: a car at 10-30 Hz); 0: the flow at the point's start
warp_integration_steps: 0
# Depth feedback: after each estimate the scene's inverse depth per node of the basis grid is
# measured from the brightness residual at the schedule's finest level and fused over time (a
# Kalman filter per node; the map moves with the estimated motion), and the next frame's
# translational basis follows it; its mean scale stays the starting basis's. 0 or 1. At 30 Hz
# it took the rotation median on 7-Scenes frames 0-349 from 0.180 to 0.121 deg (doc/accuracy.md).
# true or false: depth feedback: the translational basis follows the scene's filtered inverse depth
depth_filter: 1
# Relative std added to a node's inverse depth per frame (>= 0, at most 10): how fast the map
# forgets; the variance factor of a node's measurement for the correlation of neighbouring
# pixels (> 0); the relative std of the starting basis's depth (> 0); the relative std of each
# node's depth the basis keeps at least (>= 0), added to the basis uncertainty; every n-th row
# and column of the level measured (1..8: 2 measures a quarter of the pixels, about a quarter of
# the filter's time; on 7-Scenes frames 0-349 with inflation 3 it gave 0.123 deg / 21.3 deg /
# 6.35 mm against 0.121 / 21.4 / 6.22 for 1 and 9, doc/accuracy.md).
# relative std per frame; [0, 10]: added to a node's inverse depth every frame
depth_filter_process_noise: 0.1
# (0, inf): measurement variance factor of the depth feedback (correlated pixels)
depth_filter_inflation: 9.0
# relative std; (0, inf): uncertainty of the starting basis's inverse depth
depth_filter_prior: 2.0
# relative std; [0, inf): uncertainty of each node's depth that the basis keeps at least
depth_filter_floor: 0.3
# (0, 1]: smallest factor on the start's inverse depth a node reaches (0.02: 50 times the start's depth)
depth_filter_min_factor: 0.02
# px; [1, 8]: every n-th row and column of the level is measured by the depth feedback
depth_filter_pixel_step: 1
# true or false: ground-plane start: each translation scaled by the ground nodes' median measured inverse depth over the map's, and its vertical speed measured on the ground
depth_filter_ground_speed: 1
# [0, 1]: a node whose pixels the start's depth fits better than this fraction of the map's fit (a bounded photometric loss) starts again from the start; 0: never
depth_filter_restart_ratio: 0.0
# frames; [0, inf): ground-plane start: the body's pitch over the road, the estimated pitch rate integrated and returning to the mounting's with this time constant, pitches the ground that holds the map's scale; 0: the mounting's
depth_filter_ground_pitch_frames: 0.0
