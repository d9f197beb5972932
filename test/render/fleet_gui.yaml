# Scene of the README screenshot (doc/img/gui.png; see doc/readme/rviz.md): two emulated drones on
# 127.0.0.42-43 following a target on the paper's rectangle (Fig. 8), a pillar and a moving ball.
controller:
  geofence: {min: [-3.6, -2.6, 0.0], max: [3.6, 2.6, 2.8]}
drones:
  - name: drone1
    ip: 127.0.0.42
    x: -3.0
    y: 0.0
    target: target1
    mapping: model
  - name: drone2
    ip: 127.0.0.43
    x: 2.5
    y: -2.0
    target: person
    mapping: model
bodies:
  - name: drone1
    role: drone
  - name: drone2
    role: drone
  - name: target1
    role: target
    trajectory: {type: rectangle, center: [0.0, 0.0, 1.0], size: [3.0, 2.0], speed: 0.4}
  - name: person
    role: target
    trajectory: {type: walking_person, start: [1.5, -1.0, 1.2], area_min: [-2.5, -2.0], area_max: [2.5, 2.0],
                 speed_max: 0.8, turn_rate_max: 1.0, seed: 3}
  - name: pillar
    role: obstacle
    shape: cylinder
    dimensions: [0.15, 2.0]
    trajectory: {type: static, position: [-1.0, 1.6, 1.0]}
