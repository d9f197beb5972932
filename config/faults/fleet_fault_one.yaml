# One drone and a static target 4.2 m ahead (experiment 1's geometry): the drone flies toward it at
# ~1 m/s, the moment the fault rows of `make faults` strike. The controller knows the mocap rate
# (120 Hz, mocap_sim's), so a stopped mocap is noticed after 3 missed frames (README, failsafe).
drones:
  - name: drone_f
    ip: 127.0.0.60           # the emulator
    x: -4.2
    y: 0.0
    target: target_f
    mapping: model
controller:
  mocap_rate_hz: 120
  mocap_latency_s: 0.01
  own_lost_land_after_s: 3.0
  geofence: {min: [-6.0, -3.0, 0.0], max: [3.0, 3.0, 2.8]}
bodies:
  - {name: drone_f, role: drone}
  - {name: target_f, role: target, trajectory: {type: static, position: [0.0, 0.0, 1.0]}}
