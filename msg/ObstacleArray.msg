# The nearest distinct obstacles of one drone, for one control tick.
Header header                 # stamp = stamp of the drone pose used for the query; frame_id = world frame
string drone                  # the drone these obstacles are for
float64 influence_radius_m    # obstacles beyond this clearance were not reported [m]
pf_tracker/Obstacle[] obstacles
# The navigation function's carrot for this drone (doc/readme/safety.md): the field attracts to it
# instead of the goal when the straight way is blocked. waypoint_valid false: no plan (fly to the goal).
bool waypoint_valid
bool waypoint_direct               # the straight line to the goal is clear (the carrot is the goal)
geometry_msgs/Point waypoint       # world frame [m]
