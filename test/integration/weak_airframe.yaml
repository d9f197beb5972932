# A weak airframe on the full stack (issue 12, doc/readme/sweep.md "A weak airframe"): paper experiment 3
# (a person walking at up to 1 m/s, 1 m/s^2, the seed-3 walk of config/scenarios/exp3_person.yaml) with
# both drones on the same emulated airframe, drag and thrust gain both 30 % below the model (authority
# c1 c2 x0.49: full tilt at 0.21 rad gives 1.05 m/s^2, about what the person asks for), tilt lag 0.2 s.
# - drone_s starts at the default tilt limit, 0.21 rad; after its identification flight the controller
#   asks the driver for the recommended limit (auto_tilt_limit), holds in the firmware hover until the
#   driver has pushed it (AT*CONFIG with the ACK handshake) and read it back from the emulator's
#   configuration dump, then flies with it: it must be 0.38-0.48 rad in TRACK (from the estimate at the
#   flight's end, which may still be ~10 % off: 0.418 rad in one run against 0.439) and meet the goal
#   (RMS <= 0.15 m; at 0.21 rad it was 0.12-0.26 m, the core loop 0.13-0.25 m over 6 seeds);
# - drone_r flies with euler_angle_max 0.44 rad from the fleet file (the operator's way): no change is
#   asked, the same goal (the core loop: 0.049-0.052 m).
plant: {drag_per_s: 0.406, thrust_speed_mps: 12.46, tilt_time_constant_s: 0.2, latency_jitter_s: 0.025}
drones:
  - name: drone_s
    ip: 127.0.0.30
    x: -2.0
    y: -5.0
    target: person_s
    mapping: model
    controller: {geofence: {min: [-5.0, -8.5, 0.0], max: [5.0, -1.5, 2.8]}}
  - name: drone_r
    ip: 127.0.0.31
    x: -2.0
    y: 5.0
    target: person_r
    mapping: model
    euler_angle_max: 0.44
    controller: {geofence: {min: [-5.0, 1.5, 0.0], max: [5.0, 8.5, 2.8]}}
bodies:
  - {name: drone_s, role: drone}
  - {name: drone_r, role: drone}
  - name: person_s
    role: target
    trajectory: {type: walking_person, start: [0.0, -5.0, 1.2], area_min: [-2.5, -7.0], area_max: [2.5, -3.0],
                 speed_max: 1.0, turn_rate_max: 1.0, seed: 3}
  - name: person_r
    role: target
    trajectory: {type: walking_person, start: [0.0, 5.0, 1.2], area_min: [-2.5, 3.0], area_max: [2.5, 7.0],
                 speed_max: 1.0, turn_rate_max: 1.0, seed: 3}
experiment:
  name: weak_airframe
  kind: tracking
  duration_s: 30.0
  standoff_m: 1.0
  skip_s: 5.0
  checks:
    min_target_distance_m: 0.45
    geofence: true
    min_target_path_m: 18.0
    max_target_path_m: 28.0
  drone_checks:
    # the limit raised after the identification flight, and experiment 3's goals
    drone_s: {max_tracking_rms_m: 0.15, max_yaw_rms_deg: 10.0, euler_angle_max_rad: [0.38, 0.48],
              recommended_euler_angle_max_rad: [0.41, 0.48]}
    # the operator's limit, kept; its recommendation stays ~0.44 rad (relative to 0.21 rad, not its own limit)
    drone_r: {max_tracking_rms_m: 0.15, max_yaw_rms_deg: 10.0, euler_angle_max_rad: [0.439, 0.441],
              recommended_euler_angle_max_rad: [0.41, 0.48]}
