# What pf_tracker's AR.Drone driver publishes beside ardrone_autonomy's Navdata, on ardrone/navdata_extra,
# with the same header (stamp, frame) as the ardrone/navdata message of the same packet.
Header header
float32 batteryPercent   # [%]
uint32 state             # ctrl_state >> 16, as Navdata.state
uint32 ctrl_state        # the full demo ctrl_state: major << 16 | minor
uint32 drone_state       # the raw 32 state bits (bit 31 emergency, 30 com watchdog, 15 low battery, ...)
uint32 sequence          # navdata sequence number
