# Simulated drum sensors, room and powder deposition (read by sim::loadSensorsConfigFile,
# checked against the geometry file). Lidar mounts, drum size and valve position come from
# the geometry (platform.*); this file holds the sensor models. SI units.
sensors:
  seed: 42                      # master seed: every sensor derives its own stream from it

  room:
    ceiling_height: 4.6         # m (pulleys at 4.20)
    south_end_y: -7.0           # WEST/EAST walls end here; south of it the room is open
    people:                     # visitors in the public zone (vertical cylinders)
      count: 4
      radius: 0.20
      height: 1.75
      zone_x: [-2.2, 2.2]
      zone_y: [-6.5, -2.9]
      speed: [0.3, 1.2]         # m/s, drawn per walk
      pause: [0.0, 20.0]        # s standing still at each waypoint
    light_barrier:              # vertical plane along the south edge of the workspace
      y: -2.3
      x: [-2.6, 2.62]
      height: 2.0
    intrusions: []              # scheduled walks across the barrier, e.g.
                                # - {start: 600.0, duration: 4.0, x: 0.5, depth: 0.8}

  lidar:                        # RPLIDAR A1M8 (all three lidars)
    points_per_revolution: 720  # 0.5 deg
    rate: 1.0                   # revolutions per second
    range: [0.15, 12.0]         # m
    range_sigma_abs: 0.002      # m
    range_sigma_rel: 0.01       # of the range (datasheet: 1 % below 3 m)
    range_quantum: 0.00025      # m (the A1 reports q2 millimetres)
    dropout_probability: 0.01
    grazing_angle_deg: 80.0     # returns fade beyond this incidence
    clockwise: true             # the A1's head turns clockwise: last index measured first
    drum_core_radius: 0.08      # m, hopper core masking the horizontal lidars (in a slot)
    valve_radius: 0.03          # m
  # Lidar frames in the drum frame (rotation lidar -> drum, roll-pitch-yaw in degrees) and
  # the offset of their revolutions (s) so that they are not synchronous.
  lidar_north: {rpy_deg: [0.0, 0.0, 0.0], phase: 0.0}
  lidar_south: {rpy_deg: [0.0, 0.0, 0.0], phase: 0.333}
  lidar_vertical: {rpy_deg: [90.0, 0.0, 0.0], phase: 0.667}   # x out, y up (drum z): angle -90 deg looks down

  imu:                          # MPU-9250 accel/gyro, BNO055-like fused orientation
    rate: 100.0
    position: [0.0, 0.0, -0.05] # m, drum frame
    rpy_deg: [0.0, 0.0, 0.0]    # IMU -> drum
    accel_noise_density: 2.94e-3    # m/s^2/sqrt(Hz)  (300 ug/sqrt(Hz))
    gyro_noise_density: 1.75e-4     # rad/s/sqrt(Hz)  (0.01 deg/s/sqrt(Hz))
    accel_bias_random_walk: 1.0e-4  # m/s^3/sqrt(Hz)
    gyro_bias_random_walk: 2.0e-5   # rad/s^2/sqrt(Hz)
    accel_bias: [0.03, -0.02, 0.05] # m/s^2 at start
    gyro_bias: [0.002, -0.001, 0.0015]  # rad/s at start
    accel_range: 156.9          # m/s^2 (16 g)
    gyro_range: 34.9            # rad/s (2000 deg/s)
    orientation_sigma: 0.0175   # rad (~1 deg)

  cable_accel:                  # one MPU-6050 class accelerometer per cable, 20 cm from B
    rate: 100.0
    noise_density: 3.9e-3       # m/s^2/sqrt(Hz) (400 ug/sqrt(Hz))
    bias_sigma: 0.05            # m/s^2, drawn once per axis
    vibration_amplitude: 5.0e-5 # m, mode-1 antinode; mode n gets 1/n
    vibration_modulation_sigma: 0.3
    vibration_modulation_tau: 5.0   # s
    low_pass: 44.0              # Hz, on-chip filter
    roll_deg: [0.0, 0.0, 0.0, 0.0]  # mounting roll about each cable

  distance:                     # VL53L1X-like time of flight under the valve, looking down
    rate: 50.0
    range: [0.04, 4.0]
    sigma_abs: 0.003
    sigma_rel: 0.005
    dropout_probability: 0.002

  environment:                  # SHT31-like temperature / humidity
    rate: 1.0
    temperature: {mean: 21.0, drift_sigma: 1.5, drift_tau: 3600.0, noise: 0.1}
    humidity: {mean: 45.0, drift_sigma: 5.0, drift_tau: 3600.0, noise: 1.0}

  deposition:                   # glass micro-beads on the floor
    cell_size: 0.01             # m
    margin: 0.5                 # m around the workspace
    bulk_density: 1500.0        # kg/m^3
    repose_angle_deg: 22.0
    relax_budget_per_step: 200000   # cell visits per 10 ms step (bounded cost)
    relax_tolerance: 1.0e-7     # m
