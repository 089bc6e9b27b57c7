# Inverse kinematics of one triplet of taut cables (triplet order).
uint8[3] taut
float64[3] free_length_m
float64[3] fx_n
float64[3] fz_n
float64[3] alpha_rad
float64[3] gamma_sensor_rad
float64[3] payout_m
