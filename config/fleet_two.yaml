# Two drones, two targets, one fleet: the two-drone smoke test and a multi-drone demo.
# drone1 follows a person walking in the left half of the lab, drone2 a target on a rectangle in the
# right half; each one sees the other as a moving obstacle through the map.
controller:
  geofence: {min: [-3.6, -2.6, 0.0], max: [3.6, 2.6, 2.8]}
drones:
  - {name: drone1, ip: 127.0.0.20, real_ip: 192.168.1.11, x: -3.0, y: 0.0, z: 0.0, yaw: 0.0, target: person, mapping: model}
  - {name: drone2, ip: 127.0.0.21, real_ip: 192.168.1.12, x: 3.0, y: 0.0, z: 0.0, yaw: 3.14159, target: target2, mapping: model}
bodies:
  - {name: drone1, role: drone}
  - {name: drone2, role: drone}
  - name: person
    role: target
    trajectory: {type: walking_person, start: [-1.5, 0.0, 1.2], area_min: [-2.8, -1.8], area_max: [-0.8, 1.8],
                 speed_max: 0.8, turn_rate_max: 1.0, seed: 5}
  - name: target2
    role: target
    trajectory: {type: rectangle, center: [2.0, 0.0, 1.0], size: [2.0, 3.0], speed: 0.4}
experiment:
  name: two_drones
  kind: tracking
  duration_s: 20.0
  skip_s: 8.0
  checks:                         # judged by ground truth (/sim/<name>/truth)
    min_target_distance_m: 0.5
    geofence: true                  # the fleet's common controller/geofence box
    max_tracking_rms_m: 0.5
    max_estimate_position_rms_m: 0.05
  drone_checks:                     # both targets must really move for 20 s (person <= 0.8 m/s, rectangle 0.4 m/s)
    drone1: {min_target_path_m: 4.0}
    drone2: {min_target_path_m: 6.0, max_target_path_m: 8.5}
