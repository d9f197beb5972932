# Paper experiment 1: static target, drone 4.2 m away, fly to 1 m from it (overshoot, settling time in
# a 5 cm band, closest approach). Both command mappings fly at once, in two copies of the scene 10 m
# apart (y = -5: paper, y = +5: model), each drone with its own geofence, far beyond each other's
# obstacle influence.
drones:
  - name: drone_p
    ip: 127.0.0.20
    x: -4.2
    y: -5.0
    target: target_p
    mapping: paper
    controller: {geofence: {min: [-6.0, -8.0, 0.0], max: [3.0, -2.0, 2.8]}}
  - name: drone_m
    ip: 127.0.0.21
    x: -4.2
    y: 5.0
    target: target_m
    mapping: model
    controller: {geofence: {min: [-6.0, 2.0, 0.0], max: [3.0, 8.0, 2.8]}}
bodies:
  - {name: drone_p, role: drone}
  - {name: drone_m, role: drone}
  - {name: target_p, role: target, trajectory: {type: static, position: [0.0, -5.0, 1.0]}}
  - {name: target_m, role: target, trajectory: {type: static, position: [0.0, 5.0, 1.0]}}
experiment:
  name: exp1_static
  kind: static
  duration_s: 14.0
  standoff_m: 1.0
  settle_band_m: 0.05
  # Judged by ground truth (/sim/<name>/truth). checks: every drone; mapping_checks: per mapping (win).
  checks:
    min_target_distance_m: 0.5      # never hits the target (hull radius ~0.3 m)
    reached: true                   # ends within 10 cm of the standoff circle
    geofence: true                  # each drone stays in its own controller/geofence box
    max_estimate_position_rms_m: 0.05   # mocap + filter against truth (1 mm noise, 5 ms latency)
  mapping_checks:
    model: {max_settling_time_s: 3.0, max_overshoot_m: 0.05}   # the goals (5 cm band)
    paper: {max_settling_time_s: 6.5, max_overshoot_m: 0.10}   # today's ~5.2 s / 0.03 m with margin
