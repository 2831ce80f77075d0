# Parameter set for a car or another wheeled base outdoors at 30 Hz: scripts/evaluate's defaults
# for a base on the ground (doc/outdoors.md): the ground-plane basis from the mounting (tf or
# camera_mount: the metric scale), the ground_vehicle DOF (no sideways slip), the 30 Hz
# estimator set (config/6dof_30hz.yaml) with a translation prior of a car's scale (max_speed /
# 30 Hz / 5), and the schedule started from the motion bounds (15 m/s at 4 m, 30 deg/s) at the
# camera's size and 30 Hz, within five pyramid levels; the body's pitch over the road followed
# for 3 s (90 frames); the warp integrated along each point's path (one step). At 10 Hz:
# expected_rate 10, prior_sigma_translation 0.3 and depth_filter_ground_pitch_frames 30. Loaded
# by launch/egomotion.launch (config:=...) into the namespaces of the two nodelets. Units and
# ranges in the comments.
gradients:
  downsample: 1  # [1, 8]: integer reduction of the camera image before the pyramid
  pyramid_levels: 5  # levels; [1, 6]: levels built; must cover the estimator's schedule
  first_gradient_level: 1  # [0, 5]: images and gradients from this level on (below pyramid_levels; the schedule's finest level)
  rectify: false  # true or false: undistort with camera_info's D, R, P before the gradients
  expected_min_rate: 20.0  # Hz; (0, inf): diagnostics warn below this input and output rate
  expected_max_rate: 40.0  # Hz; (0, inf): diagnostics warn above this rate (at least expected_min_rate)
egomotion:
  dofs: ground_vehicle  # estimated DOF of base_link: pioneer (vx, wy, wz), ground_vehicle (all but vy), 6dof, or a list such as vx,wz
  # basis_file: set by the launch argument; empty = analytic bases from the parameters below
  translation_model: ground_plane  # one of constant_depth, ground_plane: scene of the analytic translational basis
  assumed_depth: 2.0  # m; (0, inf): depth of the constant_depth scene
  max_range: 10.0  # m; (0, inf): ground_plane: how far the ground's depth is known from the mounting
  far_depth: 20.0  # m; (0, inf): ground_plane: depth of rays above the horizon and of the ground beyond max_range (at least max_range)
  depth_spread: 2.0  # [0, inf): relative std of the analytic scene's inverse depth (a basis uncertainty)
  ground_spread: 0.1  # [0, inf): ground_plane: depth_spread of the nodes that see the ground within max_range
  grid_cols: 33  # nodes; [2, 1024]: columns of the analytic basis grid
  grid_rows: 33  # nodes; [2, 1024]: rows of the analytic basis grid
  # camera_mount: [0.15, 0.0, 0.4, 0.0]  # forward, left, up (m), pitch down (deg); default: tf
  base_frame: base_link  # the robot's frame (REP 105): the twist's frame
  odom_frame: odom  # the odometry's frame
  publish_tf: true  # true or false: broadcast odom_frame -> base_frame
  path_max_poses: 2000  # poses; [0, 1e+09]: poses kept in egomotion/path (0: no path)
  unestimated_variance: 1.0e+6  # (m/s)^2 or (rad/s)^2; (0, inf): variance published for the DOF not estimated (their value is 0)
  sigma_intensity: 0.02  # intensity in [0, 1]; (0, inf): std of the temporal gradient's noise (sigma_I); the floor of every pixel's weight
  sigma_flow_px: 1.0  # px (full resolution); [0, inf): flow uncertainty of the basis (sqrt of Sigma_u), isotropic
  schedule: "2:3,1:3"  # coarse-to-fine LEVEL:ITERATIONS,... (level 0: full resolution; levels 0-6, iterations 1-50, coarse first)
  prior_sigma_translation: 0.1  # m per frame; (0, inf): std of the zero-motion prior on per-frame translation
  prior_sigma_rotation: 0.1  # rad per frame; (0, inf): std of the zero-motion prior on per-frame rotation
  min_textured_fraction: 0.01  # [0, 1]: share of textured pixels below which a frame is flagged
  max_condition: 1.0e+7  # (1, inf): condition number of the scaled Hessian above which a frame is flagged
  loss: cauchy  # one of l2, cauchy, tukey: robust loss on the normalised brightness residual
  loss_scale: 2.385  # residual std; (0, inf): scale c of the robust loss, in units of the residual's modelled std
  gain_compensation: true  # true or false: estimate a global gain and offset per frame pair (auto-exposure) with the motion
  process_noise_translation: 0.0  # m/s per sqrt(s); [0, inf): constant-velocity prior: random-walk std of the velocity (0: off)
  process_noise_rotation: 0.0  # rad/s per sqrt(s); [0, inf): constant-velocity prior: random-walk std of the rotation rate (0: off)
  threads: 1  # [0, 16]: row-band threads of each accumulation pass (0: all cores)
  basis_block_px: 8  # px; [0, 64]: basis constant over blocks of at most this many pixels square (0: bilinear per pixel)
  warp_integration_steps: 1  # steps; [0, 8]: the warp's displacement over a frame: the basis's flow integrated along each point's path in this many midpoint steps (large motion per frame: a car at 10-30 Hz); 0: the flow at the point's start
  depth_filter: true  # true or false: depth feedback: the translational basis follows the scene's filtered inverse depth
  depth_filter_process_noise: 0.5  # relative std per frame; [0, 10]: added to a node's inverse depth every frame
  depth_filter_inflation: 9.0  # (0, inf): measurement variance factor of the depth feedback (correlated pixels)
  depth_filter_prior: 2.0  # relative std; (0, inf): uncertainty of the starting basis's inverse depth
  depth_filter_floor: 0.3  # relative std; [0, inf): uncertainty of each node's depth that the basis keeps at least
  depth_filter_min_factor: 0.001  # (0, 1]: smallest factor on the start's inverse depth a node reaches (0.02: 50 times the start's depth)
  depth_filter_pixel_step: 1  # px; [1, 8]: every n-th row and column of the level is measured by the depth feedback
  depth_filter_ground_speed: true  # true or false: ground-plane start: each translation scaled by the ground nodes' median measured inverse depth over the map's, and its vertical speed measured on the ground
  depth_filter_restart_ratio: 0.7  # [0, 1]: a node whose pixels the start's depth fits better than this fraction of the map's fit (a bounded photometric loss) starts again from the start; 0: never
  depth_filter_ground_pitch_frames: 90.0  # frames; [0, inf): ground-plane start: the body's pitch over the road, the estimated pitch rate integrated and returning to the mounting's with this time constant, pitches the ground that holds the map's scale; 0: the mounting's
  expected_min_rate: 20.0  # Hz; (0, inf): diagnostics warn below this input and output rate
  expected_max_rate: 40.0  # Hz; (0, inf): diagnostics warn above this rate (at least expected_min_rate)
  expected_rate: 30.0  # Hz; [0, inf): nominal frame rate of the time rules (0: the median of the last 30 frame intervals)
