# Motor velocities of the four winches (cable order of the geometry file).
# header.stamp: when the command was computed; a command older than the driver's
# command_timeout is ignored (zero stamp: not checked).
Header header
float64[4] motor_velocity_rad_s   # motor shaft, rad/s (positive = drive's positive direction)
bool enable                       # false: hold zero speed (the drives stay powered)
