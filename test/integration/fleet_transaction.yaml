# Three drones for the fleet transaction test: a and b are emulated; c's driver talks to an address
# where no drone answers (driver_ip), so c never has navdata and must be reported absent and left out.
# b tracks a body that does not exist, so TRACK is refused for b (and therefore for the fleet).
# b also runs on "ground2", a <machine> at 127.0.0.1 (roslaunch runs a local address without ssh): its
# driver and controller get a manager of their own, as on a second ground PC.
machines:
  - {name: ground2, address: 127.0.0.1}
drones:
  - {name: fa, ip: 127.0.0.70, x: -2.0, y: -1.5, target: person_t, mapping: model}
  - {name: fb, ip: 127.0.0.71, x: -2.0, y: 1.5, target: ghost, mapping: model, machine: ground2}
  - {name: fc, ip: 127.0.0.72, driver_ip: 127.0.0.79, x: 2.0, y: 0.0, target: person_t, mapping: model}
controller:
  geofence: {min: [-4.0, -4.0, 0.0], max: [4.0, 4.0, 2.8]}
bodies:
  - {name: fa, role: drone}
  - {name: fb, role: drone}
  - {name: fc, role: drone}
  - {name: person_t, role: target, trajectory: {type: static, position: [0.0, -1.5, 1.0]}}
