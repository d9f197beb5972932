# One drone following a walking person in the lab (the default of full_stack.launch).
# Keys: drones (the fleet; in simulation also the emulator's list: name, ip, x, y, z, yaw),
# controller (ControllerNodelet parameters common to all drones), bodies (motion-capture bodies for
# mocap, mocap_sim and target_sim). See doc/readme/controller.md.
controller:
  geofence: {min: [-3.6, -2.6, 0.0], max: [3.6, 2.6, 2.8]}
drones:
  - name: drone1
    ip: 127.0.0.20            # emulator address; real drone: set real_ip (used with sim:=false)
    real_ip: 192.168.1.1
    x: -3.0
    y: 0.0
    z: 0.0
    yaw: 0.0
    target: person
    mapping: model
bodies:
  - name: drone1
    role: drone
  - name: person
    role: target
    trajectory:
      type: walking_person
      start: [0.0, 0.0, 1.2]
      area_min: [-2.5, -2.0]
      area_max: [2.5, 2.0]
      speed_max: 1.0
      turn_rate_max: 1.0
      seed: 3
