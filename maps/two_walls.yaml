# Source of maps/two_walls.bt: two parallel walls 2 m apart (a corridor along x), used by the rostest.
# Regenerate: devel/lib/pf_tracker/make_map maps/two_walls.yaml maps/two_walls.bt
resolution: 0.1
solids:
  - {type: wall, from: [-2.0, 1.1], to: [2.0, 1.1], height: 2.5, thickness: 0.2}
  - {type: wall, from: [-2.0, -1.1], to: [2.0, -1.1], height: 2.5, thickness: 0.2}
