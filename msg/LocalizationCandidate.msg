# One (x, y, yaw) of B from a pair of wall constraints (C: NORTH wall, D: WEST or EAST wall).
float64 x                          # m, world
float64 y
float64 yaw_rad
string wall_c                      # "NORTH"
string wall_d                      # "WEST" or "EAST"
string lidar_c                     # "north"
string lidar_d                     # "north" or "south"
float64 variance_c_m2              # variance of the point-to-line distances of each line
float64 variance_d_m2
