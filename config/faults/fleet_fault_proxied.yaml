# Like fleet_fault_one.yaml, with ardrone_link_proxy between driver and emulator.
# One drone behind a target that walks a straight line at 1.0 m/s once tracking has started: the drone
# cruises at 1 m/s, the moment the fault rows of `make faults` strike (scripts/fault_check.py).
# The controller knows the mocap rate (120 Hz, mocap_sim's): a stopped mocap is noticed after 3 missed
# frames (doc/readme/faults.md).
drones:
  - name: drone_f
    ip: 127.0.0.60           # the emulator
    driver_ip: 127.0.0.61    # the driver talks to ardrone_link_proxy (test/integration/fault_row.launch)
    x: -2.0
    y: 0.0
    target: target_f
    mapping: model
controller:
  mocap_rate_hz: 120
  mocap_latency_s: 0.01
  own_lost_land_after_s: 3.0
  geofence: {min: [-4.0, -3.0, 0.0], max: [11.0, 3.0, 2.8]}
bodies:
  - {name: drone_f, role: drone}
  - {name: target_f, role: target,
     trajectory: {type: waypoints, points: [[-1.0, 0.0, 1.0], [9.0, 0.0, 1.0]], speed: 1.0, dwell: 0.0, loop: false}}
