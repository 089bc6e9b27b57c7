# One winch drive (CANopen CiA 402, profile velocity) at one SYNC.

# cia402_state
uint8 CIA402_UNKNOWN=0
uint8 CIA402_NOT_READY_TO_SWITCH_ON=1
uint8 CIA402_SWITCH_ON_DISABLED=2
uint8 CIA402_READY_TO_SWITCH_ON=3
uint8 CIA402_SWITCHED_ON=4
uint8 CIA402_OPERATION_ENABLED=5
uint8 CIA402_QUICK_STOP_ACTIVE=6
uint8 CIA402_FAULT_REACTION_ACTIVE=7
uint8 CIA402_FAULT=8

# link: where the master is with this drive
uint8 LINK_WAITING_BOOT_UP=0
uint8 LINK_CONFIGURING=1
uint8 LINK_STARTING=2
uint8 LINK_OPERATIONAL=3
uint8 LINK_FAILED=4

uint8 node_id
uint8 link
string link_text
uint8 nmt_state                    # from the heartbeat: 0 boot-up, 4 stopped, 5 operational, 127 pre-operational, 255 not heard
uint8 cia402_state
string cia402_state_text
uint16 statusword                  # 0x6041
int32 encoder_count                # 0x6064, encoder counts (INTEGER32, wraps)
float64 motor_angle_rad            # unwrapped motor shaft angle from the counts
float64 motor_velocity_rad_s       # 0x606C converted from 0.01 rpm
float64 commanded_velocity_rad_s   # last 0x60FF sent
bool fresh                         # this SYNC's TPDOs arrived (else last known values)
bool fault
uint16 emcy_code                   # last EMCY error code (0: none)
string fault_text
uint32 missed_syncs                # consecutive SYNCs without this drive's TPDOs
uint64 rx_frames
uint64 rejected_samples            # implausible (corrupted) PDO values ignored
