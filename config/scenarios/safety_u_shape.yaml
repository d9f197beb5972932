# Safety scenario on the full stack: a U-shaped obstacle (config/scenarios/map_u_shape.yaml) between
# the drone and its target, opening toward the drone. The paper's field alone is caught inside the U;
# with the navigation function (planned by the obstacle map nodelet) the drone goes around it, the
# safety filter keeping 0.5 m. Judged on ground truth by scripts/scenario_check.py.
controller:
  geofence: {min: [-5.5, -4.0, 0.0], max: [5.0, 4.0, 2.8]}
drones:
  - name: drone1
    ip: 127.0.0.20
    x: -4.0
    y: 0.0
    target: marker1
    mapping: model
bodies:
  - {name: drone1, role: drone}
  - {name: marker1, role: target, trajectory: {type: static, position: [3.0, 0.0, 1.0]}}
safety_scenario:
  name: safety_u_shape
  duration_s: 20.0
  standoff_m: 1.0
  reach_band_m: 0.2
  hull_radius_m: 0.3
  person_radius_m: 0.25
  body_margin_m: 0.5
  static_margin_m: 0.5
  boxes: [[0.4, -1.0, 0.6, 1.0], [-1.0, 0.8, 0.6, 1.0], [-1.0, -1.0, 0.6, -0.8]]   # [x0, y0, x1, y1] as in the map
  peer_horizontal_m: 0.6
  peer_vertical_m: 1.2
  peer_margin_m: 0.2
