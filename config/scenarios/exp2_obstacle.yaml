# Paper experiment 2: drone 5.2 m from a static target with an obstacle (a 0.2 m-radius pole, a mocap
# body) exactly on the line between them: reached or not, minimum clearance, time to goal.
# Both mappings at once in two copies of the scene (y = -5 paper, y = +5 model).
drones:
  - name: drone_p
    ip: 127.0.0.22
    x: -5.2
    y: -5.0
    target: target_p
    mapping: paper
    controller: {geofence: {min: [-7.0, -8.0, 0.0], max: [3.0, -2.0, 2.8]}}
  - name: drone_m
    ip: 127.0.0.23
    x: -5.2
    y: 5.0
    target: target_m
    mapping: model
    controller: {geofence: {min: [-7.0, 2.0, 0.0], max: [3.0, 8.0, 2.8]}}
bodies:
  - {name: drone_p, role: drone}
  - {name: drone_m, role: drone}
  - {name: target_p, role: target, trajectory: {type: static, position: [0.0, -5.0, 1.0]}}
  - {name: target_m, role: target, trajectory: {type: static, position: [0.0, 5.0, 1.0]}}
  - {name: pole_p, role: obstacle, shape: cylinder, dimensions: [0.2, 2.5],
     trajectory: {type: static, position: [-2.6, -5.0, 1.25]}}
  - {name: pole_m, role: obstacle, shape: cylinder, dimensions: [0.2, 2.5],
     trajectory: {type: static, position: [-2.6, 5.0, 1.25]}}
experiment:
  name: exp2_obstacle
  kind: obstacle
  duration_s: 18.0
  standoff_m: 1.0
  obstacles: {drone_p: pole_p, drone_m: pole_m}
  obstacle_radius_m: 0.2
  # Judged by ground truth (/sim/<name>/truth). checks: every drone; mapping_checks: per mapping (win).
  checks:
    min_target_distance_m: 0.5
    min_obstacle_distance_m: 0.35   # drone centre to pole surface: no contact (hull ~0.3 m)
    reached: true
    geofence: true                  # each drone stays in its own controller/geofence box
    max_estimate_position_rms_m: 0.05
  mapping_checks:
    model: {min_obstacle_distance_m: 1.0}   # the paper's "1 meter minimum", centre to surface
    paper: {min_obstacle_distance_m: 1.0}   # today ~1.25 m
