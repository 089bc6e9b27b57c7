# The four cable accelerometers (20 cm of cable from B), cable order of the geometry file.
# Sensor frame: x along the cable towards its pulley, y horizontal, z = x cross y.
Header header
geometry_msgs/Vector3[4] specific_force   # m/s^2 (gravity included, as an accelerometer reads)
bool[4] valid                             # false: sensor failed / no data this sample
