# State estimation (ROS-free cores in estimation/, nodes slack_detector, kinematics, ...).
# One section per part; each part reads and checks only its own section. SI units unless a
# key says otherwise.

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
  slack_timeout: 0.5            # s without a confident slack answer: slack detection lost
  max_innovation: 0.05          # m, a fix further from the estimate is refused ...
  reanchor_after_rejections: 3  # ... unless this many in a row: re-anchored on the lidar
  provisional_extra_length: 0.01  # m, the fourth cable on a first anchor made before any slack
                                # answer: slack enough that the three others hold B at the fix
  min_fix_gain: 0.5             # floor of a fix's Kalman gain: the encoders' drift between
                                # fixes is systematic (a radius error ramps), not random
  process_noise: 1.0e-8         # m^2/s, random walk of B between fixes (besides radii)
  min_fix_sigma: 5.0e-4         # m, floor of a fix's standard deviation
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
