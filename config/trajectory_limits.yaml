# The trajectory contract: what the controller's trajectory loader (src/control/trajectory.cpp,
# its TrajectoryChecks defaults) accepts, and what tools/design_trajectories designs for. Both
# read this file; change a limit here and both follow.
trajectory_limits:
  workspace_margin_m: 0.05          # the curve keeps this far inside the geometry's workspace x-y
  min_radius_of_curvature_m: 0.10   # tighter turns are a cusp for a drum hanging on cables
  min_parametric_speed: 0.05        # smallest |dC/du| of the chord-length spline (near 0: a cusp)
  min_self_intersections: 2         # the artist's curve crosses itself at least this often
  speed_m_s: [0.001, 0.2]           # trajectory.speed accepted
  max_layers: 100000                # trajectory.layers accepted: 1 to this
