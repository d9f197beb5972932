# The nearest distinct obstacles of one drone, for one control tick.
Header header                 # stamp = stamp of the drone pose used for the query; frame_id = world frame
string drone                  # the drone these obstacles are for
float64 influence_radius_m    # obstacles beyond this clearance were not reported [m]
pf_tracker/Obstacle[] obstacles
