# Motion-capture bodies: one list read by MocapNodelet (filter + odom), mocap_sim (which truths to
# observe) and target_sim (which bodies to move; only entries with a `trajectory`).
# Keys: name (topic namespace), frame (tf child frame of world -> frame, default: name),
# role (drone | target | obstacle), shape + dimensions [m] for obstacles (sphere [r], box [x, y, z],
# cylinder [r, h]), pose_topic (optional geometry_msgs/PoseStamped input instead of tf),
# trajectory (target_sim only; types: static, waypoints, rectangle, circle, figure_eight, walking_person).
bodies:
  - name: drone1
    role: drone                      # truth comes from the AR.Drone emulator (/sim/drone1/truth)
  - name: target1
    role: target
    trajectory: {type: rectangle, center: [0.0, 0.0, 1.0], size: [3.0, 2.0], speed: 0.4}   # paper Fig. 8
  - name: person
    role: target
    trajectory:
      type: walking_person
      start: [0.0, 0.0, 1.2]
      area_min: [-2.5, -2.0]
      area_max: [2.5, 2.0]
      speed_max: 1.2
      turn_rate_max: 1.0
      seed: 3
  - name: ball
    role: obstacle
    shape: sphere
    dimensions: [0.15]
    trajectory: {type: figure_eight, center: [0.0, 0.0, 1.0], half_size: [1.5, 0.75], period: 20.0}
  - name: pillar
    role: obstacle
    shape: cylinder
    dimensions: [0.15, 2.0]
    trajectory: {type: static, position: [1.0, 1.0, 1.0]}
