# Bodies of mocap_target_sim.test.
bodies:
  - name: mover
    role: obstacle
    shape: sphere
    dimensions: [0.2]
    trajectory: {type: circle, center: [0.0, 0.0, 1.0], radius: 1.0, speed: 1.0}
