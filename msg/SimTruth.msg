# Ground truth of the simulated machine, published by winch_sim for tests and analysis.
# Cable arrays follow the cable order of the geometry file.
Header header
geometry_msgs/Point b                    # B in the world frame (m)
geometry_msgs/Vector3 b_velocity         # m/s
geometry_msgs/Quaternion drum_orientation  # drum frame -> world (drum z along its axis, up)
geometry_msgs/Vector3 drum_angular_velocity  # rad/s, world frame
float64[4] free_length_m                 # unstrained free span U..B (L0)
float64[4] payout_m                      # unstrained cable from the winch drum point to B
float64[4] drum_radius_m                 # effective winch drum radius (coiled layers)
float64[4] motor_angle_rad               # motor shaft angle of each winch
float64[4] tension_n                     # cable tension at B
bool[4] slack                            # cable carries (almost) no load
int8 slack_cable                         # index of the least loaded cable
float64 powder_mass_kg                   # powder left in the drum
float64 load_mass_kg                     # total mass hanging at B
float64 valve_opening                    # 0 closed .. 1 open
float64 deposited_mass_kg                # powder on the floor so far
bool light_barrier_interrupted
