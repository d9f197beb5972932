# Identification on the full stack (issue 12): paper experiment 4's rectangle (a target at 0.5 m/s: the
# turns excite the model), both drones with the `model` mapping on an emulated airframe whose drag is
# 30 % below and thrust gain 30 % above the constants the mapping starts from (identification.test's
# plant). drone_a identifies normally and must converge; drone_b's identifier accepts at most 1.1 x the
# nominal constants, so its estimate of ~1.3 x (it scatters by ~10 % between runs) is out of bounds: it must be rejected and the
# drone must keep flying on the nominal model.
drones:
  - name: drone_a
    ip: 127.0.0.28
    x: -3.0
    y: 5.0
    target: rect_a
    mapping: model
    controller: {geofence: {min: [-5.0, 1.5, 0.0], max: [5.0, 8.5, 2.8]}}
  - name: drone_b
    ip: 127.0.0.29
    x: -3.0
    y: -5.0
    target: rect_b
    mapping: model
    controller: {geofence: {min: [-5.0, -8.5, 0.0], max: [5.0, -1.5, 2.8]}, identifier: {bound_high: 1.1}}
bodies:
  - {name: drone_a, role: drone}
  - {name: drone_b, role: drone}
  - {name: rect_a, role: target, trajectory: {type: rectangle, center: [0.0, 5.0, 1.0], size: [3.0, 2.0], speed: 0.5}}
  - {name: rect_b, role: target, trajectory: {type: rectangle, center: [0.0, -5.0, 1.0], size: [3.0, 2.0], speed: 0.5}}
experiment:
  name: identification
  kind: tracking
  duration_s: 30.0
  standoff_m: 1.0
  skip_s: 6.0
  checks:
    min_target_distance_m: 0.5
    geofence: true
    min_target_path_m: 12.0
    max_target_path_m: 16.0
    max_tracking_rms_m: 0.15
  drone_checks:
    drone_a: {max_ident_error: 0.1}
    drone_b: {ident_rejected: true}
