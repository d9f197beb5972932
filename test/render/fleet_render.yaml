# Scene of the full-stack render test (test/integration/render_full_stack.test): two emulated drones on
# this test's loopback addresses, one static target, one static sphere obstacle off the drone's path.
drones:
  - name: drone1
    ip: 127.0.0.40
    x: -2.0
    y: 0.0
    target: target1
    mapping: model
  - name: drone2
    ip: 127.0.0.41
    x: -1.0
    y: -2.0
    target: target1
    mapping: model
bodies:
  - name: drone1
    role: drone
  - name: drone2
    role: drone
  - name: target1
    role: target
    trajectory: {type: static, position: [1.5, 0.0, 1.0]}
  - name: ball
    role: obstacle
    shape: sphere
    dimensions: [0.3]
    trajectory: {type: static, position: [0.0, 2.0, 1.0]}
