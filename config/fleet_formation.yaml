# Three drones in a formation around a walking person (`make demo`, the fleet_formation rostest).
# Evenly spaced slots (120 deg; 180 deg while one is out), the first at 180 deg (west of the person),
# the ring fixed in the world. Open room (config/scenarios/map_open.yaml: no octomap).
controller:
  geofence: {min: [-5.0, -4.5, 0.0], max: [5.0, 4.5, 2.8]}
drones:
  - {name: drone1, ip: 127.0.0.20, real_ip: 192.168.1.11, x: -3.0, y: 0.0, z: 0.0, yaw: 0.0, target: person, mapping: model}
  - {name: drone2, ip: 127.0.0.21, real_ip: 192.168.1.12, x: 2.0, y: 2.5, z: 0.0, yaw: -2.2, target: person, mapping: model}
  - {name: drone3, ip: 127.0.0.22, real_ip: 192.168.1.13, x: 2.0, y: -2.5, z: 0.0, yaw: 2.2, target: person, mapping: model}
formations:
  - name: ring
    target: person
    drones: [drone1, drone2, drone3]
    even_spacing: true
    slots: [{bearing_deg: 180}]   # where the first slot is
    radius_m: 1.5
    height_m: 1.2
    frame: world                 # the ring keeps its bearings (heading: turns with the walker; slower, see README)
bodies:
  - {name: drone1, role: drone}
  - {name: drone2, role: drone}
  - {name: drone3, role: drone}
  - name: person
    role: target
    trajectory: {type: walking_person, start: [0.0, 0.0, 1.2], area_min: [-2.0, -1.5], area_max: [2.0, 1.5],
                 speed_max: 0.8, turn_rate_max: 1.0, seed: 3}
