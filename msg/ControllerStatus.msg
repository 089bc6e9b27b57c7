# What the velocity controller is doing, after every period (and on every stop).
Header header

uint8 PHASE_IDLE=0
uint8 PHASE_WAITING_FOR_POSE=1
uint8 PHASE_MOVING_TO_START=2
uint8 PHASE_PRINTING=3
uint8 PHASE_BETWEEN_LAYERS=4
uint8 PHASE_REFILLING=5
uint8 PHASE_PAUSED=6
uint8 PHASE_STOPPED=7
uint8 PHASE_FINISHED=8
uint8 phase
string state                       # the phase as text

int32 layer                        # 1-based, 0 before the first
int32 layers                       # to print
float64 arc_length_m               # along the curve on this layer
float64 curve_length_m
float64 distance_to_curve_m        # signed, positive to the left of the direction of travel
float64 height_error_m             # B's z minus the height to hold
float64 speed_m_s                  # set speed along the curve this period
float64 limit_scale                # < 1: the motor limits scaled the command down
float64 valve_opening              # 0 closed .. 1 open
float64 powder_kg                  # powder model: left in the drum
string stop_reason                 # current stop ("" when not stopped)
string last_stop_reason            # the last stop, kept after the resume
string stop_text                   # its details
uint32 stops                       # stops since start
float64 state_to_command_latency_s # /winch/state received -> /winch/command sent (wall clock)
