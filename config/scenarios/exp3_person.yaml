# Paper experiment 3: follow a walking person (up to 1 m/s), always facing it, keeping the 1 m standoff:
# tracking error (RMS, max), yaw error (RMS), minimum distance to the person.
# Both mappings at once (y = -5 paper, y = +5 model), the same seeded walk in each.
drones:
  - name: drone_p
    ip: 127.0.0.24
    x: -2.0
    y: -5.0
    target: person_p
    mapping: paper
    controller: {geofence: {min: [-5.0, -8.5, 0.0], max: [5.0, -1.5, 2.8]}}
  - name: drone_m
    ip: 127.0.0.25
    x: -2.0
    y: 5.0
    target: person_m
    mapping: model
    controller: {geofence: {min: [-5.0, 1.5, 0.0], max: [5.0, 8.5, 2.8]}}
bodies:
  - {name: drone_p, role: drone}
  - {name: drone_m, role: drone}
  - name: person_p
    role: target
    trajectory: {type: walking_person, start: [0.0, -5.0, 1.2], area_min: [-2.5, -7.0], area_max: [2.5, -3.0],
                 speed_max: 1.0, turn_rate_max: 1.0, seed: 3}
  - name: person_m
    role: target
    trajectory: {type: walking_person, start: [0.0, 5.0, 1.2], area_min: [-2.5, 3.0], area_max: [2.5, 7.0],
                 speed_max: 1.0, turn_rate_max: 1.0, seed: 3}
experiment:
  name: exp3_person
  kind: tracking
  duration_s: 30.0
  standoff_m: 1.0
  skip_s: 5.0                       # the first approach is not tracking
  checks:
    # no contact: hull radius 0.3 m + 0.15 m for the person's body. The paper mapping (tilt straight from
    # the field velocity, ~1.7 s velocity lag) swings to ~0.5 m when the person walks at it; the model
    # mapping keeps > 0.85 m. The controller's target keep-out barrier (0.7 m) is what holds it off.
    min_target_distance_m: 0.45
    geofence: true                  # each drone stays in its own controller/geofence box
    min_target_path_m: 18.0         # the person really walked (seed 3: 23.2 m in 30 s); a still person fails
    max_target_path_m: 28.0
    max_estimate_position_rms_m: 0.05
  # Judged by ground truth (/sim/<name>/truth); per mapping (wins over checks):
  mapping_checks:
    model: {max_tracking_rms_m: 0.15, max_yaw_rms_deg: 10.0}   # the goals
    paper: {max_tracking_rms_m: 0.6, max_yaw_rms_deg: 16.0}    # measured 0.42 m / 10.3 deg, with margin
