# Estimators of the state (read by the estimation area's loaders, one per section; every
# key checked, unknown keys rejected). SI units unless the key says otherwise.

lidar:                          # what the lidar estimators assume about the RPLIDAR A1M8s
  range_sigma_abs: 0.002        # m; range noise sigma = hypot(abs, rel * range)
  range_sigma_rel: 0.01         # of the range (datasheet: 1 % below 3 m)
  range: [0.15, 12.0]           # m, when a scan does not say
  drum_exclusion_radius: 0.25   # m from the drum axis: returns from the drum itself are dropped
  drum_exclusion_margin: 0.03   # m above B and below the valve
  max_tilt_deg: 20.0            # gravity farther than this from the drum axis: IMU not trusted

wall_localizer:
  yaw_range_deg: [-15.0, 15.0]  # G: yaws with which a NORTH-lidar line may be the NORTH wall
  scans_per_fix: 3              # scans per lidar in one fix
  max_gap: 0.12                 # m between successive points of a cluster (+ gap_sigma noise sigmas)
  gap_sigma: 4.0
  max_missing_rays: 4           # rays without a return bridged inside a cluster
  alignment_stride: 14          # points between the three points of the alignment test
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

height_estimator:
  cone_half_angle_deg: 20.0     # floor returns: rays within this of the drum axis
  floor_support_fraction: 0.15  # the floor: lowest level holding this share of the cone's returns
  min_floor_points: 8
  floor_inlier_sigma: 3.0       # floor: from this many noise sigmas below the floor line ...
  floor_upper_sigma: 1.5        # ... to this many above it (a heap's flank only rises)
  floor_z: 0.0                  # m, world z of the floor
  extrapolate_under_b: false    # true: floor line evaluated under B (cancels a tilt error, 2x noise)
  fictive_radius: 0.45          # m around B's vertical projection: the structure under the drum
  structure_sigma: 3.0          # higher than the floor by this many noise sigmas: structure
  min_structure_points: 3

structure:
  period: 2.0                   # s between the full scans added to the model
  voxel_size: 0.01              # m
  xy_margin: 0.3                # m around the workspace
  z_range: [-0.03, 1.5]         # m, world z kept (the floor around the structure included)
