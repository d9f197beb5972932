# Filtered state of one motion-capture body (drone, target or obstacle), world frame.
uint8 ROLE_DRONE=0
uint8 ROLE_TARGET=1
uint8 ROLE_OBSTACLE=2

Header header                # stamp of the newest mocap sample; frame_id = world frame
string name                  # body name from the configuration (e.g. drone1, person)
uint8 role                   # one of ROLE_*
bool stale                   # true when the newest sample is older than stale_after
float64 age_s                # age of the newest sample when this message was made [s]
geometry_msgs/Pose pose      # position [m] and orientation in the world frame
geometry_msgs/Twist twist    # linear [m/s] and angular [rad/s] velocity in the world frame
string shape                 # obstacle shape: "sphere", "box", "cylinder" or "" (none)
float64[] dimensions         # sphere: [radius]; box: [x, y, z]; cylinder: [radius, height] [m]
