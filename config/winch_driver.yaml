# CANopen master of the four winch drives (CiA 402 profile velocity).
# Read by cdpr_printer::can::loadWinchDriverConfig (validated; see doc/can_protocol.md).
# time_scale (machine s per wall s) may differ from 1 only on a unix:// bus (the simulator).
# Machine numbers (encoder counts per motor turn, motor speed limit) come from the
# geometry file, not from here.
winch_driver:
  bus: unix:///tmp/cdpr_can.sock   # socketcan://can0 on the machine
  node_ids: [1, 2, 3, 4]           # CANopen node IDs of the winch drives, in cable order
  master_node_id: 127              # the master's heartbeat ID (drives monitor it, 0x1016)
  sync_period: 0.01                # s, SYNC producer period
  sync_reply_timeout: 0.005        # s, publish the state when all TPDOs are in or after this
  command_timeout: 0.05            # s, no valid /winch/command for this long -> zero velocity
  drive_heartbeat_period: 0.1      # s, written to each drive's 0x1017
  heartbeat_timeout: 0.35          # s, a drive without heartbeat for this long is lost
  master_heartbeat_period: 0.05    # s, master heartbeat (0: none)
  drive_master_timeout: 0.25       # s, drives stop (fault) without master heartbeat (0: off)
  sdo_timeout: 0.1                 # s, per SDO request
  sdo_retries: 2                   # extra attempts after a timeout
  boot_timeout: 1.0                # s, wait for boot-up / operational before retrying
  max_missed_syncs: 10             # consecutive SYNCs without a drive's TPDOs -> drive lost
  enable_on_start: false           # motion needs the enable service (or this)
  command_speed_margin: 0.05       # commands above max speed * (1 + this) are rejected whole
  command_clock_tolerance: 0.05    # s, a command stamped further in the future is rejected
  stop_confirm_timeout: 0.2        # s, latched stop: halt -> quick stop -> disable voltage,
                                   # then (or when a drive is silent this long) no master heartbeat
  realtime:
    sched_fifo: false              # SCHED_FIFO for the SYNC thread (needs CAP_SYS_NICE)
    priority: 80
    lock_memory: false             # mlockall (needs RLIMIT_MEMLOCK)
