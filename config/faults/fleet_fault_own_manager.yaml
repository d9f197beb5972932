# One drone behind a target that walks a straight line at 1.0 m/s (as fleet_fault_one.yaml), its driver
# and controller in a nodelet manager of their own: the process-fault rows of `make faults` kill that
# manager (or a nodelet loader) while the drone cruises at 1 m/s (scripts/fault_check.py, trigger process).
# The controller knows the mocap rate (120 Hz).
drones:
  - name: drone_f
    own_manager: true        # driver + controller in /drone_f/manager (respawned), the process rows kill it
    ip: 127.0.0.60           # the emulator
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
