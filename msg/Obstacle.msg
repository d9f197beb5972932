# One obstacle near a drone, as seen from the drone's hull (world frame).
# What it is (the safety filter treats each kind differently; the field alike).
uint8 STATIC=0                     # map: octomap, primitive without velocity
uint8 BODY=1                       # person, moving body or primitive: non-cooperative
uint8 DRONE=2                      # another drone of the fleet: downwash ellipsoid, shared duty
string id                          # stable obstacle id ("octomap:<file>:<cluster>", "box:table", "body:drone2")
float64 clearance_m                # distance from the drone's hull to the obstacle's surface [m]
geometry_msgs/Vector3 normal       # unit vector from the obstacle toward the drone, world frame
geometry_msgs/Point nearest_point  # nearest point on the obstacle's surface, world frame [m]
geometry_msgs/Vector3 velocity     # obstacle velocity, world frame [m/s]
uint8 kind                         # STATIC, BODY or DRONE
geometry_msgs/Point center         # DRONE: the other drone's centre, world frame [m] (else zero)
