# The state of the robot estimated by the kinematics node at every /winch/state (100 Hz):
# encoder-driven lengths, certified forward kinematics, re-anchored on each lidar fix.
# Cable arrays follow the cable order of the geometry file.
Header header                      # stamp: the SYNC time of the /winch/state it comes from

uint8 STATUS_OK=0                  # certified FK, recent lidar fix, slack cable known
uint8 STATUS_DEGRADED=1            # usable, but see status_text (lidar silent, FK not certified, slack lost)
uint8 STATUS_INVALID=2             # do not steer with it
uint8 status
string status_text
bool valid                         # status != STATUS_INVALID

uint64 sequence                    # /winch/state sync_sequence it was computed from
geometry_msgs/Point b              # B in the world frame (m)
geometry_msgs/Vector3 b_velocity   # m/s, from successive states
geometry_msgs/Vector3 anchor_offset  # m, sum of the steps the lidar fixes put into b: b - anchor_offset
                                   # moves with the encoders only (no step at a fix; it drifts)
float64[9] b_covariance            # 3x3 row-major (m^2): x, y, z
float64 yaw_rad                    # drum yaw from the latest lidar fix
float64 load_mass_kg               # mass hanging at B used by the model

float64[4] free_length_m           # L0: unstrained free span U..B
float64[4] payout_m                # unstrained cable from the winch drum point to B
float64[4] drum_radius_m           # estimated mean winch drum radius
float64[4] fx_n                    # force on the cable at B, horizontal (in the cable plane)
float64[4] fz_n                    # force on the cable at B, vertical
float64[4] tension_n               # |F| at B
float64[12] inverse_jacobian       # 4x3 row-major: unit tangent of each cable at B (L0dot = J^-1 V)

int8 slack_cable                   # index of the slack cable, -1 when unknown
bool slack_from_accelerometers     # false: taken from the FK forces (sensor fallback)

bool fk_certified                  # Kantorovich certificate of this FK
float64 fk_radius_m                # radius of the certified ball
float64 fk_time_us                 # time of the FK (and its certificate)
float64 fk_cpu_time_us             # the same on the estimator thread's CPU clock (preemption excluded)
uint32 fk_uncertified_count        # consecutive FK results that did not certify
float64 lidar_fix_age_s            # since the last (x, y) fix; +inf before the first
float64 height_fix_age_s           # since the last z fix; +inf before the first
