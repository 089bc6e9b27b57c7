# Simulated plant (sim::Plant): what the simulator assumes about the real machine beyond the
# geometry file. Units SI (m, kg, s, rad, N) unless the key says otherwise.
plant:
  seed: 20240611                 # every random choice (coiling, drum yaw) derives from it

  chain:                         # each cable: chain of elastic, tension-only segments U..B
    segments: 20                 # per cable (2..128); pose error vs Irvine ~1e-7 m at 20
    slack_tension_threshold_n: 10.0   # tension at B below this: slack (taut ~370 N, slack < 3 N)
    position_tolerance_m: 1.0e-10     # NLopt xtol on B
    force_tolerance_n: 1.0e-3         # accepted net force on B at the solution
    max_evaluations: 400              # NLopt budget per minimisation
    max_pulley_iterations: 30         # outer iterations: pulley exit U from the cable direction
    pulley_tolerance_m: 1.0e-7     # m; B is polished by Newton to a net force <= 1e-6 N

  coiling:                       # winch drum: the cable is NOT guided, layers are irregular
    cable_length: 40.0           # m of cable per winch (wound + paid out), <= winch.capacity
    layer_fill: 0.40             # the cable heaps up: a layer covers ~this fraction of the width
    layer_turns_spread: 0.35     # turns/layer = (width/diameter) * fill * (1 +- spread)
    layer_pitch_factor: 0.87     # rise per layer = diameter * factor (0.87: nested layers)
    layer_pitch_spread: 0.30     # ... * (1 +- spread)
    layer_bulge_max: 0.30        # extra rise inside a layer, fraction of a diameter
    climb_turns: 1.0             # turns over which the cable climbs to the next layer

  drum:                          # drum hanging from B: damped spherical pendulum
    swing_damping_ratio: 0.03
    yaw_amplitude_deg: 3.0       # slowly varying rotation about the vertical, bounded by this
    yaw_period_s: 90.0
    yaw_response_time_s: 3.0
    powder_bulk_density: 1500.0  # kg/m^3 (glass micro-beads)
    integrator_step_s: 0.002     # RK4 sub-step

  powder:
    flow_rate: 0.0056            # kg/s through the fully open valve (2.56 t over 126 h); the
                                 # deposition lays exactly what leaves the drum
    initial_mass: 50.0           # kg at start (<= platform.powder_capacity)

  equilibrium_every_n_steps: 1   # quasi-static equilibrium solved every n plant steps
  motion_filter_time_constant_s: 0.03   # low-pass on finite-difference velocity/acceleration of B
