# A height measured by the vertical lidar. On /cdpr/lidar_height: z of B in the world frame.
# On /cdpr/fictive_height: height above the floor of the structure under the valve.
Header header                      # stamp: the time the measurement refers to
float64 height_m
float64 variance_m2
uint32 points_used
bool valid
string text
