# The velocity controller (read by control::loadControllerConfigFile; every key optional,
# every present key checked). SI units.
velocity_controller:
  lateral_gain_per_s: 1.0        # correction towards the curve
  vertical_gain_per_s: 0.5       # correction to the layer height
  max_correction_m_s: 0.03
  slack_gain_m_s_per_rad: 0.02   # slack cable: L0dot -= gain (gamma_t - gamma_m - target)
  slack_target_rad: 0.06         # ~5 mm of extra length on a 2.5 m cable
  max_slack_rate_m_s: 0.01
  max_motor_speed_fraction: 0.9  # of the motor's 4000 rpm
  max_motor_accel_rad_s2: 400.0
  tracking_window_m: 0.15        # closest point searched within this arc length
  ideal_cables: false            # true: J^-1 of straight rigid cables, not Irvine (an ablation only)

supervisor:
  stale_state_s: 0.05            # an older /cdpr/state stops the machine
  light_barrier_auto_resume: true
  light_barrier_hold_s: 5.0      # after the barrier clears
  light_barrier_timeout_s: 0.5   # its topic silent for longer counts as interrupted (fail closed)
  state_fault_auto_resume: true  # stale / invalid / uncertified state: resume once good again ...
  state_fault_hold_s: 2.0        # ... for this long (other stops wait for ~resume)
  start_tolerance_m: 0.005
  approach_speed_m_s: 0.03
  between_layers_s: 5.0
  ramp_s: 2.0
  powder_flow_kg_s: 0.0056       # valve open: 2.56 t over 126 h of printing
  refill_below_kg: 1.0
  min_free_length_m: 0.3
  max_free_length_m: 8.0
  workspace_margin_m: 0.0
  layers: 0                      # 0: the trajectory's

initial_powder_kg: 50.0
