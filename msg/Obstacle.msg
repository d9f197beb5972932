# One obstacle near a drone, as seen from the drone's hull (world frame).
string id                          # stable obstacle id ("octomap:<file>:<cluster>", "box:table", "body:drone2")
float64 clearance_m                # distance from the drone's hull to the obstacle's surface [m]
geometry_msgs/Vector3 normal       # unit vector from the obstacle toward the drone, world frame
geometry_msgs/Point nearest_point  # nearest point on the obstacle's surface, world frame [m]
geometry_msgs/Vector3 velocity     # obstacle velocity, world frame [m/s]
