# Which cable is slack, from the cable accelerometers (cable order of the geometry file).
Header header

uint8 SOURCE_ACCELEROMETERS=0      # gamma_t - gamma_m of the cable sensors
uint8 SOURCE_FK=1                  # sensors failed: the least loaded cable of the FK
uint8 SOURCE_NONE=2                # nothing to go by
uint8 source
int8 slack_cable                   # -1: all four look taut / unknown
bool confident                     # false: do not re-anchor on it
string text

float64[4] gamma_t_rad             # model angle of the taut cable at the sensor (DESIGN.md convention)
float64[4] gamma_m_rad             # measured angle (low-passed accelerometer)
float64[4] gamma_error_rad         # gamma_t - gamma_m
float64 slack_extra_length_m       # dL0: estimated extra unstrained length of the slack cable
bool[4] sensor_ok
float64[4] vibration_rms_m_s2      # high-pass part of the signal, for wear monitoring
float64[4] vibration_frequency_hz  # its dominant frequency
float64[4] taut_fraction           # share of the time each cable was taut since start
float64 temperature_c
float64 humidity_percent
