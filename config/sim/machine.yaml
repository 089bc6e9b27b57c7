# The simulated machine as a whole (sim::MachineSimulator): drives on the bus and the start.
# The plant (plant.yaml) and the sensors (sensors.yaml) have their own files.
machine:
  node_ids: [1, 2, 3, 4]        # CANopen node IDs of the winch drives, cable order
  velocity_time_constant: 0.02  # s, first-order motor velocity loop of the simulated drives
  start:
    pose: [0.0, 0.3, 1.0]       # m, B at start (inside the workspace)
    slack_cable: 3              # cable left slack at start (0-based, geometry order)
    slack_extra: 0.02           # m of extra length over its chord
  step: 0.01                    # s, simulation step (plant, drives and sensors)
  nan_burst_points: 40          # samples turned into NaN per revolution during a NaN burst
