# bench_latency: one drone; the driver talks to 127.0.0.28 where the benchmark's UDP proxy sits,
# the emulator binds 127.0.0.29 (the proxy forwards both ways and timestamps every AT datagram).
controller:
  geofence: {min: [-3.6, -2.6, 0.0], max: [3.6, 2.6, 2.8]}
drones:
  - {name: drone1, ip: 127.0.0.29, driver_ip: 127.0.0.28, x: -2.0, y: 0.0, z: 0.0, yaw: 0.0, target: person, mapping: model}
bodies:
  - {name: drone1, role: drone}
  - name: person
    role: target
    trajectory: {type: walking_person, start: [0.0, 0.0, 1.2], area_min: [-2.5, -2.0], area_max: [2.5, 2.0],
                 speed_max: 1.0, turn_rate_max: 1.0, seed: 3}
