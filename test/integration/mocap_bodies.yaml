# Bodies of the mocap rostest (mocap_sim_pipeline.test).
bodies:
  - name: circler                # moving target: 1 m/s circle
    role: target
    trajectory: {type: circle, center: [0.0, 0.0, 1.0], radius: 1.0, speed: 1.0}
  - name: hidden                 # occluded by mocap_sim for 1 s (see ~occlusions in the .test file)
    role: obstacle
    shape: box
    dimensions: [0.5, 0.5, 1.0]
    frame: hidden_body
    trajectory: {type: static, position: [2.0, 0.0, 0.5]}
  - name: posed                  # fed by the test node on a PoseStamped topic, no tf
    role: target
    pose_topic: /posed/pose_in
