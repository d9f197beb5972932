# Safety scenario on the full stack: a person walks at 1.5 m/s straight through a hovering drone (the
# drone holds 1 m off its own static marker). The person is an obstacle for the drone (it tracks
# someone else). Judged on ground truth by scripts/scenario_check.py: hull clearance to the person never
# below the 0.5 m margin, back at its standoff at the end. (Core-only twins: body_side_* of `make scenarios`.)
controller:
  geofence: {min: [-4.0, -5.0, 0.0], max: [4.0, 5.0, 2.8]}
drones:
  - name: drone1
    ip: 127.0.0.20
    x: 0.0
    y: 0.0
    target: marker1
    mapping: model
bodies:
  - {name: drone1, role: drone}
  - {name: marker1, role: target, trajectory: {type: static, position: [1.0, 0.0, 1.0]}}
  - {name: person, role: target,
     trajectory: {type: waypoints, points: [[0.0, -4.5, 1.0], [0.0, 4.5, 1.0]], speed: 1.5, loop: false}}
safety_scenario:
  name: safety_person_crossing
  duration_s: 14.0
  standoff_m: 1.0
  reach_band_m: 0.2
  hull_radius_m: 0.3
  person_radius_m: 0.25
  body_margin_m: 0.5
  peer_horizontal_m: 0.6
  peer_vertical_m: 1.2
  peer_margin_m: 0.2
