# Safety scenario on the full stack: two drones fly at each other along one line (each tracks a static
# marker beyond the other's start). Judged on ground truth (/sim/<drone>/truth) by
# scripts/scenario_check.py: the drones never come inside the downwash ellipsoid plus its margin,
# both arrive. (The core-only twin is `two_head_on` of `make scenarios`.)
controller:
  geofence: {min: [-5.0, -3.0, 0.0], max: [5.0, 3.0, 2.8]}
drones:
  - name: drone1
    ip: 127.0.0.20
    x: -3.0
    y: 0.0
    target: marker1
    mapping: model
  - name: drone2
    ip: 127.0.0.21
    x: 3.0
    y: 0.0
    yaw: 3.14159
    target: marker2
    mapping: model
bodies:
  - {name: drone1, role: drone}
  - {name: drone2, role: drone}
  - {name: marker1, role: target, trajectory: {type: static, position: [4.5, 0.0, 1.0]}}
  - {name: marker2, role: target, trajectory: {type: static, position: [-4.5, 0.0, 1.0]}}
safety_scenario:
  name: safety_head_on
  duration_s: 16.0
  standoff_m: 1.0
  reach_band_m: 0.2          # a drone has arrived within this of its standoff circle (at the end)
  hull_radius_m: 0.3
  person_radius_m: 0.25      # targets are people: an obstacle for every drone but their own
  body_margin_m: 0.5
  peer_horizontal_m: 0.6     # the filter's downwash ellipsoid between centres
  peer_vertical_m: 1.2
  peer_margin_m: 0.2
