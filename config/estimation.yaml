# The estimators of the state (ROS-free cores in estimation/; nodes wall_localizer,
# height_estimator, slack_detector, kinematics). One section per part; each part reads and
# checks only its own section (unknown keys in it are rejected). SI units unless the key says
# otherwise.

lidar:                          # what the lidar estimators assume about the RPLIDAR A1M8s
  range_sigma_abs: 0.002        # m; range noise sigma = hypot(abs, rel * range)
  range_sigma_rel: 0.01         # of the range (datasheet: 1 % below 3 m)
  range: [0.15, 12.0]           # m, when a scan does not say
  drum_exclusion_radius: 0.25   # m from the drum axis: returns from the drum itself are dropped
  drum_exclusion_margin: 0.03   # m above B and below the valve
  max_tilt_deg: 20.0            # gravity farther than this from the drum axis: IMU not trusted
  tilt_correction: true         # false: scans taken as level, the IMU ignored (an ablation only)
  level_at_start: 2.0           # s: the IMU levelled at rest over its first samples (the drum
                                # hangs plumb: removes the accelerometer's bias); 0: off
  level_time_constant: 600.0    # s: then the mean gravity over this time is the drum axis (the
                                # bias walks ~1 mrad in 2 h; the drum is plumb on average); 0: once

wall_localizer:
  yaw_range_deg: [-15.0, 15.0]  # G: yaws with which a NORTH-lidar line may be the NORTH wall
  scans_per_fix: 3              # scans per lidar in one fix
  max_gap: 0.12                 # m between successive points of a cluster (+ gap_sigma noise sigmas)
  gap_sigma: 4.0
  max_missing_rays: 4           # rays without a return bridged inside a cluster
  alignment_angle_deg: 7.0      # between the three points of the alignment test (14 rays of 0.5 deg)
  alignment_sigma: 4.0          # deviation from their chord allowed, in noise sigmas
  min_cluster_points: 15
  min_cluster_length: 0.4       # m
  outlier_sigma: 3.0            # robust refit of a line without points beyond this
  merge_angle_deg: 2.0          # lines of one lidar this close are one wall (successive scans)
  merge_offset: 0.06            # m
  max_yaw_mismatch_deg: 4.0     # D line's yaw vs the C line's
  max_line_variance: 0.01       # m^2: noisier lines are not walls
  duplicate_distance: 0.03      # m: candidates closer than this (and duplicate_yaw_deg) are one
  duplicate_yaw_deg: 1.0
  max_candidates: 12
  workspace_margin: 0.3         # m: candidates with B farther outside the workspace rank last
  gate_sigma: 4.0               # refinement: points farther from every wall than this ...
  gate_min: 0.03                # ... (m, at least) are not used
  window_margin: 0.05           # m about the EAST window's edges where points are not used
  max_iterations: 10
  yaw_rate_sigma_deg_s: 0.5     # prior of the yaw rate estimated over the scans (0: not estimated)
  min_points_per_direction: 30  # points needed on NORTH and on WEST/EAST
  max_jump: 0.15                # m: a tracked fix this far from the prediction is refused
  max_yaw_jump_deg: 3.0
  confirm_max_distance: 0.10    # m: an operator's measurement farther from every candidate is refused
  relocalize_after_failures: 2  # tracking failures in a row before the start-up search runs again ...
  relocalize_max_distance: 0.5  # m: ... taking the candidate nearest to the last fix within this ...
  relocalize_max_rms: 0.02      # m: ... whose residuals' RMS is at most this (a 3 cm/s drum smears one scan by ~1 cm RMS)

height_estimator:
  cone_half_angle_deg: 20.0     # floor returns: rays within this of the drum axis
  floor_support_fraction: 0.15  # the floor: lowest level holding this share of the cone's returns
  min_floor_points: 20          # a fix on fewer floor returns is refused
  floor_inlier_sigma: 3.0       # floor: from this many noise sigmas below the floor line ...
  floor_upper_sigma: 1.5        # ... to this many above it (a heap's flank only rises)
  floor_z: 0.0                  # m, world z of the floor
  extrapolate_under_b: false    # true: floor line evaluated under B (cancels a tilt error, 2x noise)
  fictive_radius: 0.45          # m around B's vertical projection: the structure under the drum
  structure_sigma: 3.0          # higher than the floor by this many noise sigmas: structure
  min_structure_points: 3
  use_known_structure: true     # cone returns on or beside the laid track are left out of the
                                # floor while enough others remain
  wide_cone_half_angle_deg: 50.0  # fewer than min_cone_floor_points returns off the track (the
  min_cone_floor_points: 24     # cone along or across it): the floor beside it within this

structure:
  period: 2.0                   # s between the full scans added to the model
  voxel_size: 0.01              # m
  xy_margin: 0.3                # m around the workspace
  z_range: [-0.03, 1.5]         # m, world z kept (the floor around the structure included)
  track_cell: 0.01              # m, cells of the laid track's footprint (where B has been)
  track_revisit_time: 60.0      # s away before B over a cell again counts as a new layer there
  ridge_half_width: 0.018       # m, one layer's ridge each side of the track (flow / speed /
                                # density as a heap at the angle of repose); k layers: sqrt(k) x
  track_margin: 0.02            # m beyond it: B's x-y error, the rays' footprint
  height_map_cell: 0.02         # m, cells of the measured structure (layer_NNN.pcd), <= 0.02
  height_map_returns: 8         # a cell is the mean of its last this many returns,
  height_map_min_returns: 3     # known once it has this many (one return: ~1 cm of noise)

# Cable accelerometers -> which cable is slack and by how much (slack_detector node).
slack_detector:
  sample_rate: 100.0            # Hz, of the accelerometers (vibration analysis)
  low_pass_time_constant: 0.3   # s, on the specific force before gamma_m
  magnitude_time_constant: 30.0 # s, mean |specific force| (the sensor's own g); the angle is
                                # asin(f_x / |f|): the vibration is transverse (y, z)
  enter_threshold_deg: 2.0      # gamma_t - gamma_m above: slack (taut cables stay < ~0.5 deg)
  exit_threshold_deg: 1.0       # the slack cable is taut again below (hysteresis)
  stuck_time: 0.3               # s of bit-identical readings: the sensor is stuck
  sensor_timeout: 0.25          # s without a sample: silent
  settle_time: 1.0              # s of good samples before a (re)started sensor is trusted
  vibration_high_pass: 2.0      # Hz: the vibration is what this low-pass leaves
  max_extra_length: 0.3         # m, search range of the extra-length inversion
  max_state_age: 0.5            # s, robot state (B) older than this: no model angle

# Encoders + certified FK, re-anchored on lidar fixes (kinematics node).
kinematics:
  initial_drum_radius: 0.065    # m, mean winch drum radius before any estimate (the ~12
                                # layers of 40 m of cable on the reference drum)
  drum_radius_range: [0.03, 0.15]   # m, plausible radii (bare core .. full drum)
  estimate_radius: true         # false: radii stay at initial_drum_radius
  radius_estimator:
    initial_relative_sigma: 0.05    # 1-sigma of the initial radius, relative
    window: 30                  # fixes in the least-squares fit of pay-out against drum angle
                                # (it forgets: the coiling is irregular, layers build)
    min_fixes: 8                # fewest fixes in the window for a fit
    min_payout_change: 0.1      # m, the window's fixes must span this much pay-out
    max_relative_step: 0.01     # largest change of a radius per fix (the coil changes slowly)
    payout_sigma: 0.003         # m, 1-sigma of a fix's pay-out (lidar noise on the cable)
  initial_mass: 60.0            # kg hanging at B at start (empty drum + powder)
  powder_flow_rate: 0.0056      # kg/s through the fully open valve (mass model)
  max_uncertified: 10           # consecutive uncertified FK before the state is invalid
  fix_degraded_age: 3.0         # s without an x-y (or z) fix: degraded, encoders only (fixes
                                # are stamped at their scans, so 1-2 s old when they arrive)
  fix_invalid_age: 10.0         # s: invalid
  height_fix_invalid_age: 60.0  # s, the same for z (the print can hide the floor for a while;
                                # the encoders and the x-y fixes keep z meanwhile)
  slack_timeout: 0.5            # s without a confident slack answer: slack detection lost
  max_innovation: 0.05          # m, a fix further from the estimate is refused ...
  reanchor_after_rejections: 3  # ... unless this many in a row: re-anchored on the lidar
  provisional_extra_length: 0.01  # m, the fourth cable on a first anchor made before any slack
                                # answer: slack enough that the three others hold B at the fix
  min_fix_gain: 0.3             # floor of a fix's Kalman gain: the encoders' drift between
                                # fixes is systematic (a radius error ramps), not random
  outlier_sigma: 2.5            # a fix beyond this many sigmas (state + fix) is weighted down
                                # (Huber); from the third in a row it is drift: full gain
  process_noise: 1.0e-8         # m^2/s, random walk of B between fixes (besides radii)
  min_fix_sigma: 0.002          # m, floor of a fix's standard deviation: the localiser's formal
                                # covariance (hundreds of points) says 0.3 mm, its fixes while
                                # moving are 2.2 mm RMS off (the main job)
  min_anchor_tension: 10.0      # N, a cable is re-anchored only with this IK tension: a barely
                                # loaded one sags by w^2 L^3/(24 T^2), hypersensitive to B
  taut_gamma_tolerance_deg: 2.0 # a triplet cable with gamma_t - gamma_m above this is not taut:
                                # its length comes from its measured angle instead
  slack_lag: 0.3                # s, the slack detector's angles describe the cables this much
                                # earlier (its low-pass)
  max_extra_length: 0.3         # m, search range of the extra-length inversion
  speed_bound: 0.1              # m/s, B's speed bound: uncertainty of the first fix's older
                                # half; an FK state further than speed_bound x dt ...
  max_stale_states: 3           # consecutive SYNCs with a drive silent before degraded
  max_step_jump: 0.01           # ... + this (m) from the last one is refused (encoder glitch)
