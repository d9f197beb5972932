# State of one drone's controller, published on every control update (and at 2 Hz when idle).
uint8 LANDED=0
uint8 TAKING_OFF=1
uint8 HOVER=2
uint8 TRACK=3
uint8 LANDING=4
uint8 EMERGENCY=5

Header header                        # frame_id = world frame
string drone                         # drone name (its namespace without '/')
uint8 mode                           # one of the constants above
string mode_name                     # the same mode as text
string mapping                       # command mapping in use: "paper" or "model"
bool own_state_ok                    # drone odometry fresh and valid
bool target_ok                       # target odometry fresh and valid
string hold_reason                   # why the drone is in its own hover right now ("" if not)
string last_refusal                  # reason of the last refused mode change ("" if none)
float32 battery_percent              # from navdata [%]; -1 if unknown
string link_state                    # driver link: "OK", "NO_NAVDATA", "UNKNOWN"
geometry_msgs/Point goal             # the point the field attracts to (the goal, or the navigation carrot), world frame [m]
geometry_msgs/Point navigation_goal  # TRACK: the standoff goal the navigation function plans toward, world frame [m]
geometry_msgs/Vector3 position_error # q_g - q_d, world frame [m]
float64 yaw_error_rad                # wrapped heading error toward the target [rad]
geometry_msgs/Vector3 v_attractive   # attractive part of the field, world frame [m/s]
geometry_msgs/Vector3 v_repulsive    # sum of repulsive parts, world frame [m/s]
geometry_msgs/Vector3 v_desired      # field + keep-out, before the safety filter, world frame [m/s]
geometry_msgs/Vector3 v_command      # the velocity flown: the safety filter's output, world frame [m/s]
float64 nearest_clearance_m          # smallest obstacle clearance; +inf if none [m]
geometry_msgs/Twist cmd_vel          # the command fractions sent to the driver
string degraded_reason               # computed, but holding with avoidance because of this ("" if not)
string failsafe                      # the failsafe in force: "land: ...", "emergency: ...", "hover: ...", "hold: ...", "safety: infeasible"; "" if none
string safety_status                 # last-stage filter: "ok", "active", "infeasible", "disabled" ("" when not computed)
string safety_worst                  # id of its most binding row ("" when none): an obstacle id, "geofence:+x", "speed"
float64 safety_worst_distance_m      # that row's barrier value: clearance - margin (ellipsoid metric for drones) [m]
float64 safety_min_distance_m        # smallest barrier value over all hazards (negative: inside a margin) [m]
float64 safety_relaxation_mps        # infeasible: the largest violation left of a body/drone row [m/s]
float64 safety_horizontal_decel_mps2  # horizontal braking the barriers plan with: min(safety/horizontal_decel_mps2, safety/horizontal_decel_fraction x full-tilt acceleration of the model in use) [m/s^2]
float64 field_lambda1_per_s          # the field's position gain in this step: lambda1_per_s, lowered to lambda1_lagged_per_s on a slow loop (latency + tilt lag of the model in use) [1/s]
float64 field_approach_accel_mps2    # the deceleration the approach profile plans with: approach_accel_mps2 x min(1, approach authority) [m/s^2]
bool safety_measured_violation       # the measured velocity already closes faster than any command can recover
# Adaptation (issue 12): the horizontal model the mapping used in this step, and the identifier.
bool model_identified                # the identified c1, c2, latency are in use (else the fixed constants)
float64 model_drag_per_s             # c1 used [1/s]
float64 model_thrust_speed_mps       # c2 used [m/s]
float64 model_latency_s              # command latency the predictor used (after the mocap sample's age) [s]
float64 euler_angle_max  # the firmware tilt limit the mapping scales its fractions to now (raised after the identification flight when auto_tilt_limit) [rad]
float64 recommended_euler_angle_max  # tilt limit at which this airframe (model in use) accelerates at full tilt like the nominal one at 0.21 rad: set it as the drone's euler_angle_max (fleet file) on a weak airframe [rad]
geometry_msgs/Vector3 trim_bias      # steady acceleration bias estimate cancelled, world frame (zero when off) [m/s^2]
float64 predicted_yaw_rad            # heading the command was rotated into the body frame with [rad]
bool ident_enabled                   # the identifier runs (parameter identify)
bool ident_valid                     # it has an estimate inside its bounds
float64 ident_drag_per_s             # its c1 estimate (nominal while not valid) [1/s]
float64 ident_thrust_speed_mps       # its c2 estimate [m/s]
float64 ident_delay_s                # its best command latency [s]
float64 ident_confidence             # 0..1 (1 - relative std dev / 20 %); used from identify_min_confidence (0.5)
float64 ident_excitation             # smallest eigenvalue of its windowed information [-]
uint32 ident_updates                 # windows it has learnt from
bool identifying                     # HOVER: the identification flight after takeoff is under way (parameter identify_after_takeoff), or the tilt-limit change it asked for (auto_tilt_limit)
bool identification_done             # this flight's identification flight ended with a confident estimate
