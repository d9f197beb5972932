# The fleet at a glance, published by the fleet node on /fleet/state at 2 Hz.
Header header
FleetMember[] drones
