# Paper experiment 4 (Fig. 8): a target moving along a 3 m x 2 m rectangle at 0.5 m/s; tracking error
# and the path plot. Both mappings at once (y = -5 paper, y = +5 model).
drones:
  - name: drone_p
    ip: 127.0.0.26
    x: -3.0
    y: -5.0
    target: rect_p
    mapping: paper
    controller: {geofence: {min: [-5.0, -8.5, 0.0], max: [5.0, -1.5, 2.8]}}
  - name: drone_m
    ip: 127.0.0.27
    x: -3.0
    y: 5.0
    target: rect_m
    mapping: model
    controller: {geofence: {min: [-5.0, 1.5, 0.0], max: [5.0, 8.5, 2.8]}}
bodies:
  - {name: drone_p, role: drone}
  - {name: drone_m, role: drone}
  - {name: rect_p, role: target, trajectory: {type: rectangle, center: [0.0, -5.0, 1.0], size: [3.0, 2.0], speed: 0.5}}
  - {name: rect_m, role: target, trajectory: {type: rectangle, center: [0.0, 5.0, 1.0], size: [3.0, 2.0], speed: 0.5}}
experiment:
  name: exp4_rectangle
  kind: tracking
  duration_s: 30.0
  standoff_m: 1.0
  skip_s: 6.0
  # Judged by ground truth (/sim/<name>/truth). checks: every drone; mapping_checks: per mapping (win).
  checks:
    min_target_distance_m: 0.5
    geofence: true                  # each drone stays in its own controller/geofence box
    min_target_path_m: 12.0         # 0.5 m/s for 30 s = 15 m along the rectangle (measured 15.0 m)
    max_target_path_m: 16.0
    max_estimate_position_rms_m: 0.05
  mapping_checks:
    model: {max_tracking_rms_m: 0.15, max_yaw_rms_deg: 10.0}   # the goal (RMS <= 0.15 m)
    paper: {max_tracking_rms_m: 0.3, max_yaw_rms_deg: 10.0}    # measured 0.17 m / 5.5 deg, with margin
