# Two drones whose controller and driver run on "ground2", a second computer reached over ssh
# (test/integration/remote_machines.test: scripts/remote_stack.py starts an sshd on the run's
# <PF_LOOPBACK_NET>.2 and fills in address, ssh_port, user and env_loader below at run time).
# The master, the map, mocap and the emulator stay on the first address. The flight is
# config/fleet_two.yaml's: drone1 follows a walking person, drone2 a target on a rectangle.
machines:
  - {name: ground2, address: 127.0.0.2}
controller:
  geofence: {min: [-3.6, -2.6, 0.0], max: [3.6, 2.6, 2.8]}
drones:
  - {name: drone1, ip: 127.0.0.20, x: -3.0, y: 0.0, z: 0.0, yaw: 0.0, target: person, mapping: model, machine: ground2}
  - {name: drone2, ip: 127.0.0.21, x: 3.0, y: 0.0, z: 0.0, yaw: 3.14159, target: target2, mapping: model, machine: ground2}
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
  name: remote_machines
  kind: tracking
  duration_s: 14.0
  skip_s: 7.0
  startup_timeout_s: 90.0         # sshd, the ssh session and the remote roslaunch child come first
  checks:                         # judged by ground truth (/sim/<name>/truth)
    min_target_distance_m: 0.5
    geofence: true
    max_tracking_rms_m: 0.5
    max_estimate_position_rms_m: 0.05
  drone_checks:
    drone1: {min_target_path_m: 2.5}
    drone2: {min_target_path_m: 4.5, max_target_path_m: 6.5}
