# The winch drives after one SYNC, published as soon as every drive's TPDOs are in
# (or after sync_reply_timeout).
Header header                      # stamp: time of the SYNC

uint8 SAFETY_STARTING=0            # drives booting / being configured
uint8 SAFETY_READY=1               # all operational, motion not enabled
uint8 SAFETY_ENABLED=2             # all in operation enabled: commands are applied
uint8 SAFETY_STOPPED=3             # a fault stopped all drives: call recover, then enable

uint64 sync_sequence               # SYNC number since the driver started
bool complete                      # every drive is operational and answered this SYNC
float64 reply_delay_s              # SYNC to the last reply (or to the timeout)
uint8 safety
string safety_text
string stop_reason                 # why SAFETY_STOPPED (first cause)
bool enable_requested
bool command_timeout               # no valid command in force (timed out or rejected): zero speed
bool bus_off
bool bus_error_passive
WinchDriveState[] drives           # cable order
