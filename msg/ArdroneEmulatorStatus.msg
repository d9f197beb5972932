# State of one emulated AR.Drone (ardrone_emulator, /sim/<name>/status): what the drone sees.
Header header
string name
uint32 drone_state        # navdata state bits (31 emergency, 30 com watchdog, 13 com lost, 15 low battery, 0 flying)
uint16 control_state      # demo ctrl_state major: 0 default/emergency, 2 landed, 3 flying, 4 hovering, 6 taking off, 8 landing
float32 battery_percent   # [%]
bool subscribed           # a client receives navdata
bool pcmd_progressive     # last PCMD received had flag bit 0 (false: the drone's own hover)
float32 pcmd_roll         # last PCMD arguments received, fractions [-1, 1]
float32 pcmd_pitch
float32 pcmd_gaz
float32 pcmd_yaw
float64 pcmd_age          # [s] since the last PCMD arrived (-1: never)
float64 hover_since       # [s] since arriving PCMDs switched to hover (-1: progressive)
bool watchdog_hold        # no command for com_watchdog seconds: the emulator holds hover
uint32 last_ref           # last AT*REF argument
uint64 at_accepted
uint64 at_rejected
uint64 navdata_sent
# Configuration the drone holds (what it applied, not what a client asked):
string firmware_profile
uint64 configs_ignored    # CONFIGs refused for want of the multiconfig session's CONFIG_IDS
float32 euler_angle_max   # [rad] limits in effect
float32 control_vz_max    # [m/s]
float32 control_yaw       # [rad/s]
float32 altitude_max      # [m] (inf: unlimited)
