# Default parameter set: all six degrees of freedom of base_link (vx, vy, vz, wx, wy, wz),
# for hand-held or aerial cameras. Loaded by launch/egomotion.launch into
# the namespaces of the two nodelets. Units and ranges in the comments.
gradients:
  downsample: 1            # integer reduction of the camera image before the pyramid, 1..8
  pyramid_levels: 2        # levels built; must cover the estimator's schedule, 1..6
  first_gradient_level: 1  # images and gradients from this level on (the schedule's finest level; 0: all)
  rectify: false           # undistort with camera_info D, R, P first (set by the launch argument)
  expected_min_rate: 100.0 # Hz; diagnostics warn outside [min, max]
  expected_max_rate: 200.0 # Hz
egomotion:
  dofs: 6dof               # pioneer (vx, wy, wz), 6dof, or a list such as "vx,wz"
  # basis_file: set by the launch argument; empty = analytic bases from the parameters below
  translation_model: constant_depth  # constant_depth or ground_plane (floor under base_link)
  assumed_depth: 2.0       # m, constant_depth scene, > 0
  max_range: 10.0          # m, ground_plane: rays above the horizon see this far, > 0
  depth_spread: 0.0        # relative std of the analytic scene's inverse depth (basis uncertainty), >= 0
  grid_cols: 33            # basis grid nodes, 2..1024
  grid_rows: 33
  # camera_mount: [0.15, 0.0, 0.4, 0.0]  # forward, left, up (m), pitch down (deg); default: tf
  base_frame: base_link    # REP 105 frames
  odom_frame: odom
  publish_tf: true         # broadcast odom -> base_link
  path_max_poses: 2000     # poses kept in egomotion/path, >= 0 (0: no path)
  unestimated_variance: 1.0e+6  # (m/s)², (rad/s)² of the DOF not estimated (published as 0)
  sigma_intensity: 0.02    # σ_I, Dt noise std, intensity in [0, 1]; (0, 1)
  sigma_flow_px: 1.0       # √Σu, basis flow uncertainty, full-resolution px; [0, 10]
  schedule: "1:2"      # coarse-to-fine LEVEL:ITERATIONS (level 0 = full resolution)
  prior_sigma_translation: 0.1  # m per frame, > 0
  prior_sigma_rotation: 0.1     # rad per frame, > 0
  min_textured_fraction: 0.01   # below: frame flagged, [0, 1]
  max_condition: 1.0e+7          # scaled-Hessian condition above which: flagged, > 1
  loss: l2                 # robust loss on the brightness residual: l2, cauchy or tukey
  loss_scale: 2.385        # its scale, in residual standard deviations, > 0
  gain_compensation: false # estimate a global gain and offset per frame pair (auto-exposure)
  process_noise_translation: 0.0  # constant-velocity prior, m/s per √s; 0 = off
  process_noise_rotation: 0.0     # rad/s per √s; 0 = off
  threads: 1               # row-band threads of the estimator (0: all cores), 0..16
  basis_block_px: 8        # basis W constant over blocks of at most 8×8 px (0: bilinear), 0..64
  depth_filter: false      # depth feedback: the translational basis follows the scene's filtered depth
  depth_filter_process_noise: 0.1  # relative std added per frame to a node's inverse depth, [0, 10]
  depth_filter_inflation: 9.0      # measurement variance factor (correlated pixels), > 0
  depth_filter_prior: 2.0          # relative std of the starting basis's depth, > 0
  depth_filter_floor: 0.3          # relative std of each node's depth the basis keeps, >= 0
  depth_filter_pixel_step: 1       # every n-th row and column of the level measured, 1..8
  expected_min_rate: 100.0 # Hz, diagnostics
  expected_max_rate: 200.0
